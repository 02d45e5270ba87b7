// Independent numerical quadrature of the coordinate definitions (methods.md sections 2, 3),
// for cross-checking the closed forms. Adaptive: each triangle is integrated with a
// Duffy-mapped tensor Gauss-Legendre rule and split in four until the parent and children
// estimates agree to a tolerance.
#pragma once

#include <array>
#include <functional>
#include <vector>

#include "cagebake/grids/cage.h"

namespace cagebake::testing {

// Integral over triangle (a, b, c) of f(p, barycentric) -> 4 values, to absolute `tolerance`.
using Integrand = std::function<std::array<double, 4>(const Vec3& p, const Vec3& bary)>;
std::array<double, 4> integrateTriangle(const Vec3& a, const Vec3& b, const Vec3& c, const Integrand& f,
                                        double tolerance);

// lambda_i(x) of mean value coordinates by quadrature of W_i.
std::vector<double> meanValueByQuadrature(const Cage& cage, const Vec3& x, double tolerance);

// omega (#V) then psi (#T) of Green coordinates by quadrature.
std::vector<double> greenByQuadrature(const Cage& cage, const Vec3& x, double tolerance);

}  // namespace cagebake::testing
