#include "adaptive_test_support.h"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cagebake::testing {

using harmonic::SampleClass;

ImplicitDomain implicitDomain(int n, const std::function<double(const Point&)>& phi,
                              const std::vector<std::function<double(const Point&)>>& functions, double tinyTheta) {
  ImplicitDomain d;
  auto& in = d.input;
  in.nx = in.ny = in.nz = n;
  in.tinyTheta = tinyTheta;
  in.classes.assign(std::size_t(n) * n * n, SampleClass::Outside);
  const auto flat = [n](int x, int y, int z) { return std::int64_t(x) + std::int64_t(n) * (y + std::int64_t(n) * z); };
  for (int z = 1; z + 1 < n; ++z)
    for (int y = 1; y + 1 < n; ++y)
      for (int x = 1; x + 1 < n; ++x)
        if (phi({double(x), double(y), double(z)}) < 0.0) in.classes[std::size_t(flat(x, y, z))] = SampleClass::Unknown;
  d.values.columns = std::int32_t(functions.size());
  std::vector<std::int32_t> columns(functions.size());
  for (std::size_t c = 0; c < functions.size(); ++c) columns[c] = std::int32_t(c);
  std::vector<double> row(functions.size());
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const std::int64_t s = flat(x, y, z);
        if (in.classes[std::size_t(s)] != SampleClass::Unknown) continue;
        for (int dir = 0; dir < 6; ++dir) {
          int q[3] = {x, y, z};
          q[dir >> 1] += (dir & 1) ? 1 : -1;
          if (in.classes[std::size_t(flat(q[0], q[1], q[2]))] == SampleClass::Unknown) continue;
          // Bisection on [0, 1] for phi(p + t e) = 0 (phi < 0 at 0, >= 0 at 1, or the outer layer).
          const Point a{double(x), double(y), double(z)};
          Point e{0, 0, 0};
          e[std::size_t(dir >> 1)] = (dir & 1) ? 1.0 : -1.0;
          const auto at = [&](double t) { return Point{a[0] + t * e[0], a[1] + t * e[1], a[2] + t * e[2]}; };
          double lo = 0.0, hi = 1.0;
          if (phi(at(1.0)) < 0.0) hi = 1.0;  // outer layer: the crossing is taken at the sample
          else
            for (int it = 0; it < 200 && hi - lo > 0.0; ++it) {
              const double mid = 0.5 * (lo + hi);
              if (mid == lo || mid == hi) break;
              (phi(at(mid)) < 0.0 ? lo : hi) = mid;
            }
          const double theta = hi;
          for (std::size_t c = 0; c < functions.size(); ++c) row[c] = functions[c](at(theta));
          const std::int32_t r = d.values.addRow(columns.data(), row.data(), int(functions.size()));
          in.cuts.push_back({s, dir, theta, r});
        }
      }
  return d;
}

Eigen::SparseMatrix<double> toEigen(const harmonic::CsrMatrix& a) {
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(a.value.size());
  for (std::int32_t i = 0; i < a.rows; ++i)
    for (std::int64_t e = a.rowStart[std::size_t(i)]; e < a.rowStart[std::size_t(i) + 1]; ++e)
      t.emplace_back(i, a.column[std::size_t(e)], a.value[std::size_t(e)]);
  Eigen::SparseMatrix<double> m(a.rows, a.cols);
  m.setFromTriplets(t.begin(), t.end());
  return m;
}

Eigen::VectorXd solveCholesky(const harmonic::CsrMatrix& a, const Eigen::VectorXd& b) {
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> llt(toEigen(a));
  if (llt.info() != Eigen::Success) throw std::runtime_error("solveCholesky: factorisation failed");
  return llt.solve(b);
}

Eigen::VectorXd solveCg(const harmonic::CsrMatrix& a, const Eigen::VectorXd& b) {
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
  cg.setTolerance(1e-15);
  cg.setMaxIterations(20000);
  const Eigen::SparseMatrix<double> m = toEigen(a);  // cg keeps a reference
  cg.compute(m);
  Eigen::VectorXd x = cg.solve(b);
  if (cg.info() != Eigen::Success && cg.error() > 1e-13) throw std::runtime_error("solveCg: no convergence");
  return x;
}

RuntimeSampler::RuntimeSampler(const std::vector<harmonic::StoredNode>& stored, const std::vector<double>& nodeValues,
                               int levels) {
  std::vector<std::vector<std::pair<std::uint64_t, double>>> perLevel(static_cast<std::size_t>(levels));
  std::array<std::int32_t, 3> extent{1, 1, 1};
  for (const auto& s : stored) {
    perLevel[std::size_t(s.level)].push_back({harmonic::packKey(s.i, s.j, s.k), nodeValues[std::size_t(s.node)]});
    extent = {std::max(extent[0], (s.i << s.level) + 1), std::max(extent[1], (s.j << s.level) + 1),
              std::max(extent[2], (s.k << s.level) + 1)};
  }
  for (int l = 0; l < levels; ++l) {
    auto& v = perLevel[std::size_t(l)];
    std::sort(v.begin(), v.end());
    std::vector<std::uint64_t> keys;
    std::vector<double> vals;
    for (const auto& e : v) {
      keys.push_back(e.first);
      vals.push_back(e.second);
    }
    sets_.push_back(harmonic::SparseCells::fromSortedKeys(
        {(extent[0] >> l) + 2, (extent[1] >> l) + 2, (extent[2] >> l) + 2}, std::move(keys)));
    values_.push_back(std::move(vals));
  }
}

bool RuntimeSampler::sample(const Point& p, double& value, int& level) const {
  for (int l = 0; l < int(sets_.size()); ++l) {
    const double s = double(1 << l);
    std::int64_t c[3];
    double t[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = std::int64_t(std::floor(p[std::size_t(a)] / s));
      t[a] = p[std::size_t(a)] / s - double(c[a]);
    }
    double v = 0.0;
    bool all = true;
    for (int k = 0; k < 8 && all; ++k) {
      const std::int64_t idx = sets_[std::size_t(l)].find(c[0] + (k & 1), c[1] + ((k >> 1) & 1), c[2] + (k >> 2));
      if (idx < 0) {
        all = false;
        break;
      }
      const double w = ((k & 1) ? t[0] : 1 - t[0]) * (((k >> 1) & 1) ? t[1] : 1 - t[1]) * ((k >> 2) ? t[2] : 1 - t[2]);
      v += w * values_[std::size_t(l)][std::size_t(idx)];
    }
    if (all) {
      value = v;
      level = l;
      return true;
    }
  }
  return false;
}

}  // namespace cagebake::testing
