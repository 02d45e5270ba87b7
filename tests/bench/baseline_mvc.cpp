#include "baseline_mvc.h"

#include <cmath>
#include <vector>

namespace cagebake::bench {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Dimensionless thresholds of the pseudocode: an angle (pi - h) and a sine (s_i).
constexpr double kEpsAngle = 1e-12;
// Length threshold, times the cage diagonal: the on-vertex test d_j < eps.
constexpr double kEpsLength = 1e-12;

double sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

}  // namespace

BaselineMeanValue::BaselineMeanValue(const Cage& cage) : cage_(cage), epsLength_(kEpsLength * cage.diagonal) {}

void BaselineMeanValue::evaluate(const Vec3& x, double* lambda) const {
  const std::size_t nv = cage_.vertexCount();
  std::vector<double> d(nv);
  std::vector<Vec3> u(nv);
  for (std::size_t j = 0; j < nv; ++j) {
    lambda[j] = 0.0;
    d[j] = norm(cage_.vertices[j] - x);
  }
  for (std::size_t j = 0; j < nv; ++j)
    if (d[j] < epsLength_) {  // x on vertex j: return f_j, i.e. the unit weight of j
      lambda[j] = 1.0;
      return;
    }
  for (std::size_t j = 0; j < nv; ++j) u[j] = (1.0 / d[j]) * (cage_.vertices[j] - x);

  double totalW = 0.0;
  for (const Triangle& t : cage_.triangles) {
    const std::size_t id[3] = {t[0], t[1], t[2]};
    double l[3], theta[3];
    for (int i = 0; i < 3; ++i) {
      l[i] = norm(u[id[(i + 1) % 3]] - u[id[(i + 2) % 3]]);
      theta[i] = 2.0 * std::asin(l[i] / 2.0);
    }
    const double h = (theta[0] + theta[1] + theta[2]) / 2.0;
    if (kPi - h < kEpsAngle) {
      // x lies on t: 2D barycentric coordinates.
      double w[3], sum = 0.0;
      for (int i = 0; i < 3; ++i) {
        w[i] = std::sin(theta[i]) * d[id[(i + 2) % 3]] * d[id[(i + 1) % 3]];
        sum += w[i];
      }
      for (std::size_t j = 0; j < nv; ++j) lambda[j] = 0.0;
      for (int i = 0; i < 3; ++i) lambda[id[i]] += w[i] / sum;
      return;
    }
    double c[3], s[3];
    const double detSign = sign(det(u[id[0]], u[id[1]], u[id[2]]));
    bool coplanar = false;
    for (int i = 0; i < 3; ++i) {
      c[i] = (2.0 * std::sin(h) * std::sin(h - theta[i])) / (std::sin(theta[(i + 1) % 3]) * std::sin(theta[(i + 2) % 3])) - 1.0;
      s[i] = detSign * std::sqrt(1.0 - c[i] * c[i]);
      if (std::abs(s[i]) <= kEpsAngle) coplanar = true;
    }
    if (coplanar) continue;  // x lies outside t on the same plane: ignore t
    for (int i = 0; i < 3; ++i) {
      const int ip = (i + 1) % 3, im = (i + 2) % 3;
      const double w = (theta[i] - c[ip] * theta[im] - c[im] * theta[ip]) / (d[id[i]] * std::sin(theta[ip]) * s[im]);
      lambda[id[i]] += w;  // totalF += w_i f_i with f = the vertex's unit vector
      totalW += w;
    }
  }
  for (std::size_t j = 0; j < nv; ++j) lambda[j] /= totalW;
}

}  // namespace cagebake::bench
