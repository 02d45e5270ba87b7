#include "baseline_green.h"

#include <cmath>

namespace cagebake::bench {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kCollinear = 1e-12;   // relative: p on the line of the edge
constexpr double kEpsLength = 1e-12;   // times the cage diagonal: |w| > eps

double sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

}  // namespace

double baselineGCTriInt(const Vec3& p, const Vec3& v1, const Vec3& v2, const Vec3& eta) {
  const Vec3 e = v2 - v1;
  if (norm(cross(e, p - v1)) <= kCollinear * norm(e) * norm(p - v1)) return 0.0;
  const double alpha = std::acos(dot(v2 - v1, p - v1) / (norm(v2 - v1) * norm(p - v1)));
  const double beta = std::acos(dot(v1 - p, v2 - p) / (norm(v1 - p) * norm(v2 - p)));
  const double lambda = squaredNorm(p - v1) * std::sin(alpha) * std::sin(alpha);
  const double c = squaredNorm(p - eta);
  const double thetas[2] = {kPi - alpha, kPi - alpha - beta};
  double I[2];
  for (int k = 0; k < 2; ++k) {
    const double S = std::sin(thetas[k]), C = std::cos(thetas[k]);
    I[k] = -sign(S) / 2.0 *
           (2.0 * std::sqrt(c) * std::atan(std::sqrt(c) * C / std::sqrt(lambda + S * S * c)) +
            std::sqrt(lambda) *
                std::log((2.0 * std::sqrt(lambda) * S * S / ((1.0 - C) * (1.0 - C))) *
                         (1.0 - 2.0 * c * C / (c * (1.0 + C) + lambda + std::sqrt(lambda * lambda + lambda * c * S * S)))));
  }
  return -1.0 / (4.0 * kPi) * std::abs(I[0] - I[1] - std::sqrt(c) * beta);
}

BaselineGreen::BaselineGreen(const Cage& cage) : cage_(cage), epsLength_(kEpsLength * cage.diagonal) {}

void BaselineGreen::evaluate(const Vec3& x, double* omega, double* psi) const {
  const Vec3 origin{};
  for (std::size_t i = 0; i < cage_.vertexCount(); ++i) omega[i] = 0.0;
  for (std::size_t j = 0; j < cage_.triangleCount(); ++j) {
    const Triangle& t = cage_.triangles[j];
    const Vec3& n = cage_.normals[j];
    Vec3 v[3];
    for (int l = 0; l < 3; ++l) v[l] = cage_.vertices[t[l]] - x;
    const Vec3 p = dot(v[0], n) * n;
    double s[3], I[3], II[3];
    Vec3 N[3];
    for (int l = 0; l < 3; ++l) {
      const Vec3& a = v[l];
      const Vec3& b = v[(l + 1) % 3];
      s[l] = sign(dot(cross(a - p, b - p), n));
      I[l] = baselineGCTriInt(p, a, b, origin);
      II[l] = baselineGCTriInt(origin, b, a, origin);
      const Vec3 q = cross(b, a);
      N[l] = (1.0 / norm(q)) * q;
    }
    const double Isum = -std::abs(s[0] * I[0] + s[1] * I[1] + s[2] * I[2]);
    psi[j] = -Isum;
    const Vec3 w = Isum * n + II[0] * N[0] + II[1] * N[1] + II[2] * N[2];
    if (norm(w) > epsLength_)
      for (int l = 0; l < 3; ++l) {
        const Vec3& Nn = N[(l + 1) % 3];
        omega[t[l]] += dot(Nn, w) / dot(Nn, v[l]);
      }
  }
}

}  // namespace cagebake::bench
