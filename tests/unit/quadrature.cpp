#include "quadrature.h"

#include <cmath>

namespace cagebake::testing {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Gauss-Legendre nodes and weights on [0, 1] by Newton iteration on P_n.
struct GaussRule {
  std::vector<double> x, w;
  explicit GaussRule(int n) {
    for (int i = 0; i < n; ++i) {
      double z = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 0.0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1.0, p1 = z;
        for (int k = 2; k <= n; ++k) {
          const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = n * (z * p1 - p0) / (z * z - 1.0);
        const double dz = p1 / dp;
        z -= dz;
        if (std::abs(dz) < 1e-16) break;
      }
      x.push_back(0.5 * (1.0 - z));
      w.push_back(1.0 / ((1.0 - z * z) * dp * dp));
    }
  }
};

const GaussRule& rule() {
  static const GaussRule r(8);
  return r;
}

std::array<double, 4> basicRule(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& ba, const Vec3& bb,
                                const Vec3& bc, const Integrand& f) {
  // Duffy map of the unit square onto the triangle: (s, t) -> a + s (b - a) + s t (c - b).
  const double twiceArea = norm(cross(b - a, c - a));
  std::array<double, 4> sum{};
  const GaussRule& g = rule();
  for (std::size_t i = 0; i < g.x.size(); ++i)
    for (std::size_t j = 0; j < g.x.size(); ++j) {
      const double s = g.x[i], t = g.x[j];
      const double l1 = s * (1.0 - t), l2 = s * t, l0 = 1.0 - s;
      const Vec3 p = l0 * a + l1 * b + l2 * c;
      const Vec3 bary = l0 * ba + l1 * bb + l2 * bc;
      const auto v = f(p, bary);
      const double weight = g.w[i] * g.w[j] * s * twiceArea;
      for (int k = 0; k < 4; ++k) sum[k] += weight * v[k];
    }
  return sum;
}

std::array<double, 4> adaptive(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& ba, const Vec3& bb,
                               const Vec3& bc, const Integrand& f, double tolerance, const std::array<double, 4>& whole,
                               int depth) {
  const Vec3 ab = 0.5 * (a + b), bc2 = 0.5 * (b + c), ca = 0.5 * (c + a);
  const Vec3 bab = 0.5 * (ba + bb), bbc = 0.5 * (bb + bc), bca = 0.5 * (bc + ba);
  const std::array<double, 4> parts[4] = {basicRule(a, ab, ca, ba, bab, bca, f), basicRule(ab, b, bc2, bab, bb, bbc, f),
                                          basicRule(ca, bc2, c, bca, bbc, bc, f), basicRule(ab, bc2, ca, bab, bbc, bca, f)};
  std::array<double, 4> sum{};
  double error = 0.0;
  for (int k = 0; k < 4; ++k) {
    sum[k] = parts[0][k] + parts[1][k] + parts[2][k] + parts[3][k];
    error = std::max(error, std::abs(sum[k] - whole[k]));
  }
  // Stop at the tolerance, at the rounding floor of the estimate (the integrand itself is only accurate to ~1e-14 relative
  // for cages far from the origin), or at depth 14.
  double magnitude = 0.0;
  for (int k = 0; k < 4; ++k)
    for (const auto& part : parts) magnitude = std::max(magnitude, std::abs(part[k]));
  if (error <= tolerance || error <= 1e-13 * magnitude || depth >= 14) return sum;
  const std::array<double, 4> r[4] = {
      adaptive(a, ab, ca, ba, bab, bca, f, tolerance / 2, parts[0], depth + 1),
      adaptive(ab, b, bc2, bab, bb, bbc, f, tolerance / 2, parts[1], depth + 1),
      adaptive(ca, bc2, c, bca, bbc, bc, f, tolerance / 2, parts[2], depth + 1),
      adaptive(ab, bc2, ca, bab, bbc, bca, f, tolerance / 2, parts[3], depth + 1)};
  for (int k = 0; k < 4; ++k) sum[k] = r[0][k] + r[1][k] + r[2][k] + r[3][k];
  return sum;
}

}  // namespace

std::array<double, 4> integrateTriangle(const Vec3& a, const Vec3& b, const Vec3& c, const Integrand& f,
                                        double tolerance) {
  const Vec3 ba{1, 0, 0}, bb{0, 1, 0}, bc{0, 0, 1};
  return adaptive(a, b, c, ba, bb, bc, f, tolerance, basicRule(a, b, c, ba, bb, bc, f), 0);
}

std::vector<double> meanValueByQuadrature(const Cage& cage, const Vec3& x, double tolerance) {
  std::vector<double> W(cage.vertexCount(), 0.0);
  for (std::size_t t = 0; t < cage.triangleCount(); ++t) {
    const Triangle& tri = cage.triangles[t];
    const Vec3& n = cage.normals[t];
    const auto r = integrateTriangle(
        cage.vertices[tri[0]], cage.vertices[tri[1]], cage.vertices[tri[2]],
        [&](const Vec3& p, const Vec3& bary) {
          const Vec3 d = p - x;
          const double r2 = dot(d, d);
          const double k = dot(d, n) / (r2 * r2);
          return std::array<double, 4>{bary.x * k, bary.y * k, bary.z * k, 0.0};
        },
        tolerance);
    for (int k = 0; k < 3; ++k) W[tri[k]] += r[k];
  }
  double sum = 0.0;
  for (double w : W) sum += w;
  for (double& w : W) w /= sum;
  return W;
}

std::vector<double> greenByQuadrature(const Cage& cage, const Vec3& x, double tolerance) {
  std::vector<double> out(cage.vertexCount() + cage.triangleCount(), 0.0);
  for (std::size_t t = 0; t < cage.triangleCount(); ++t) {
    const Triangle& tri = cage.triangles[t];
    const Vec3& n = cage.normals[t];
    const auto r = integrateTriangle(
        cage.vertices[tri[0]], cage.vertices[tri[1]], cage.vertices[tri[2]],
        [&](const Vec3& p, const Vec3& bary) {
          const Vec3 d = p - x;
          const double rr = norm(d);
          const double k = dot(d, n) / (4.0 * kPi * rr * rr * rr);
          return std::array<double, 4>{bary.x * k, bary.y * k, bary.z * k, 1.0 / (4.0 * kPi * rr)};
        },
        tolerance);
    for (int k = 0; k < 3; ++k) out[tri[k]] += r[k];
    out[cage.vertexCount() + t] = r[3];
  }
  return out;
}

}  // namespace cagebake::testing
