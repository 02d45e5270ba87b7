// Limiting a weights row to K influences (influence_limit.h): the support, then the QP on it.
#include "cagebake/runtime/influence_limit.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cagebake {
namespace {

// Fixed capacity: the QP's matrices live on the stack (no allocation per row).
using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxFitInfluences, kMaxFitInfluences>;
using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxFitInfluences, 1>;

// The K positions of vals[0..n) that `better` ranks first, in increasing position order.
template <class Better>
void chooseSupport(std::size_t n, int K, std::vector<std::uint32_t>& order, Better better) {
  if (order.size() < n) order.resize(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = std::uint32_t(k);
  std::nth_element(order.begin(), order.begin() + (K - 1), order.begin() + std::ptrdiff_t(n), better);
  std::sort(order.begin(), order.begin() + K);
}

// The old top-K rule (sparsify in binder.cpp): the K largest |a|, divided by their sum.
std::size_t keepLargest(const std::uint32_t* cols, const double* vals, std::size_t n, int K, std::uint32_t* outCols,
                        double* outVals, std::vector<std::uint32_t>& order) {
  chooseSupport(n, K, order, [vals](std::uint32_t a, std::uint32_t b) {
    const double fa = std::fabs(vals[a]), fb = std::fabs(vals[b]);
    return fa > fb || (fa == fb && a < b);  // positions increase with the column
  });
  double kept = 0.0;
  for (int k = 0; k < K; ++k) kept += vals[order[std::size_t(k)]];
  if (!(kept != 0.0) || !std::isfinite(kept)) kept = 1.0;  // nothing sensible to normalise by
  for (int k = 0; k < K; ++k) {
    outCols[k] = cols[order[std::size_t(k)]];
    outVals[k] = vals[order[std::size_t(k)]] / kept;
  }
  return std::size_t(K);
}

// min 1/2 w'Hw - g'w subject to sum w = 1, w >= 0, from the feasible w (primal active set:
// free variables solve the equality-constrained problem; a blocking variable is fixed at 0; a
// fixed one with a negative multiplier is released). H is symmetric positive definite, so the
// minimiser is unique and each iteration strictly lowers the objective (no cycling in exact
// arithmetic; the iteration cap only guards rounding).
void solveSimplexQp(const Matrix& H, const Vector& g, Vector& w) {
  const int K = int(w.size());
  bool freeVar[kMaxFitInfluences];
  for (int i = 0; i < K; ++i) freeVar[i] = w[i] > 0.0;
  const double tolerance = 1e-13 * H.diagonal().maxCoeff();
  Matrix Hf;
  Vector gf, ones, u, v;
  int index[kMaxFitInfluences];
  for (int iteration = 0; iteration < 4 * K + 8; ++iteration) {
    int m = 0;
    for (int i = 0; i < K; ++i)
      if (freeVar[i]) index[m++] = i;
    Hf.resize(m, m);
    gf.resize(m);
    for (int a = 0; a < m; ++a) {
      gf[a] = g[index[a]];
      for (int b = 0; b < m; ++b) Hf(a, b) = H(index[a], index[b]);
    }
    const Eigen::LLT<Matrix> llt(Hf);
    ones.setOnes(m);
    u = llt.solve(gf);
    v = llt.solve(ones);
    const double nu = (u.sum() - 1.0) / v.sum();
    // The free variables' minimiser z = u - nu v; step towards it until a variable reaches 0.
    double step = 1.0;
    int blocking = -1;
    for (int a = 0; a < m; ++a) {
      const double z = u[a] - nu * v[a], wi = w[index[a]];
      if (z < 0.0 && wi - z > 0.0 && wi / (wi - z) < step) {
        step = wi / (wi - z);
        blocking = index[a];
      }
    }
    for (int a = 0; a < m; ++a) w[index[a]] += step * (u[a] - nu * v[a] - w[index[a]]);
    if (blocking >= 0) {
      w[blocking] = 0.0;
      freeVar[blocking] = false;
      continue;
    }
    // At the minimiser on the free set: release the fixed variable with the most negative
    // multiplier lambda_i = (H w - g)_i + nu, if any.
    int release = -1;
    double most = -tolerance;
    for (int i = 0; i < K; ++i) {
      if (freeVar[i]) continue;
      const double lambda = H.row(i).dot(w) - g[i] + nu;
      if (lambda < most) {
        most = lambda;
        release = i;
      }
    }
    if (release < 0) return;
    freeVar[release] = true;
  }
}

std::size_t fitRow(const std::vector<Vec3>& cage, double L, const Vec3& x, const std::uint32_t* cols, const double* vals,
                   std::size_t n, int K, std::uint32_t* outCols, double* outVals, std::vector<std::uint32_t>& order) {
  chooseSupport(n, K, order, [vals](std::uint32_t a, std::uint32_t b) {
    return vals[a] > vals[b] || (vals[a] == vals[b] && a < b);
  });
  // H = Q'Q / L^2 + mu I with Q's columns (c_i - x) / L: |Q w|^2 = |sum w_i c_i - x|^2 / L^2
  // whenever sum w = 1. g = mu w0.
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::ColMajor, 3, kMaxFitInfluences> Q(3, K);
  Vector w0(K);
  double kept = 0.0;
  for (int k = 0; k < K; ++k) kept += std::max(0.0, vals[order[std::size_t(k)]]);
  for (int k = 0; k < K; ++k) {
    const std::uint32_t c = cols[order[std::size_t(k)]];
    if (c >= cage.size()) throw std::invalid_argument("limitRowInfluences: column beyond the cage");
    const Vec3 q = (1.0 / L) * (cage[c] - x);
    Q(0, k) = q.x;
    Q(1, k) = q.y;
    Q(2, k) = q.z;
    // A row whose largest weights are not positive has no prior: start uniform.
    w0[k] = kept > 0.0 ? std::max(0.0, vals[order[std::size_t(k)]]) / kept : 1.0 / K;
  }
  Matrix H = Matrix::Zero(K, K);
  H.noalias() += Q.transpose() * Q;
  H.diagonal().array() += kFitCloseness;
  const Vector g = kFitCloseness * w0;
  Vector w = w0;
  solveSimplexQp(H, g, w);
  double sum = 0.0;
  for (int k = 0; k < K; ++k) sum += w[k];
  std::size_t out = 0;
  for (int k = 0; k < K; ++k) {
    if (!(w[k] > 0.0)) continue;  // the QP put it on the bound: not an influence
    outCols[out] = cols[order[std::size_t(k)]];
    outVals[out] = w[k] / sum;
    ++out;
  }
  return out;
}

}  // namespace

std::size_t limitRowInfluences(const std::vector<Vec3>& cage, double lengthScale, const Vec3& x,
                               const std::uint32_t* cols, const double* vals, std::size_t n, int K,
                               InfluenceChoice choice, std::uint32_t* outCols, double* outVals,
                               InfluenceLimitWorkspace& workspace) {
  if (K < 1) throw std::invalid_argument("limitRowInfluences: K must be >= 1");
  if (!(lengthScale > 0.0) || !std::isfinite(lengthScale))
    throw std::invalid_argument("limitRowInfluences: the length scale must be positive");
  if (n <= std::size_t(K)) {
    if (outCols != cols) std::copy(cols, cols + n, outCols);
    if (outVals != vals) std::copy(vals, vals + n, outVals);
    return n;
  }
  if (resolveInfluenceChoice(choice, cage.size(), K) == InfluenceChoice::Largest || K > kMaxFitInfluences)
    return keepLargest(cols, vals, n, K, outCols, outVals, workspace.order);
  return fitRow(cage, lengthScale, x, cols, vals, n, K, outCols, outVals, workspace.order);
}

InfluenceChoice resolveInfluenceChoice(InfluenceChoice choice, std::size_t cageVertices, int K) {
  if (choice != InfluenceChoice::Auto) return choice;
  return cageVertices >= std::size_t(kAutoFitVerticesPerInfluence) * std::size_t(std::max(K, 0)) ? InfluenceChoice::Fit
                                                                                                  : InfluenceChoice::Largest;
}

InfluenceChoice influenceChoiceNamed(const std::string& name) {
  if (name == "fit") return InfluenceChoice::Fit;
  if (name == "largest") return InfluenceChoice::Largest;
  if (name == "auto") return InfluenceChoice::Auto;
  throw std::invalid_argument("influence choice must be fit, largest or auto, got '" + name + "'");
}

const char* influenceChoiceName(InfluenceChoice choice) {
  return choice == InfluenceChoice::Fit ? "fit" : choice == InfluenceChoice::Largest ? "largest" : "auto";
}

SparseRows limitInfluences(const BoundWeights& weights, int K, InfluenceChoice choice) {
  if (K < 1) throw std::invalid_argument("limitInfluences: K must be >= 1");
  const SparseRows& in = weights.vertexWeights;
  const std::size_t P = in.rows();
  if (weights.model.points.size() != P) throw std::invalid_argument("limitInfluences: one row per model point");
  const double L = referencedBounds(weights.cageVertices, weights.cageTriangles).diagonal();
  // Room for min(n, K) entries per row, then compacted in row order.
  std::vector<std::uint64_t> room(P + 1, 0);
  for (std::size_t p = 0; p < P; ++p)
    room[p + 1] = room[p] + std::min<std::uint64_t>(in.offsets[p + 1] - in.offsets[p], std::uint64_t(K));
  std::vector<std::uint32_t> cols(room[P]);
  std::vector<double> vals(room[P]);
  std::vector<std::uint32_t> counts(P);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, P, 512), [&](const tbb::blocked_range<std::size_t>& r) {
    InfluenceLimitWorkspace workspace;
    for (std::size_t p = r.begin(); p != r.end(); ++p) {
      const std::uint64_t b = in.offsets[p];
      counts[p] = std::uint32_t(limitRowInfluences(weights.cageVertices, L, weights.model.points[p], in.columns.data() + b,
                                                   in.values.data() + b, in.offsets[p + 1] - b, K, choice,
                                                   cols.data() + room[p], vals.data() + room[p], workspace));
    }
  });
  SparseRows out;
  out.offsets.reserve(P + 1);
  out.columns.reserve(room[P]);
  out.values.reserve(room[P]);
  for (std::size_t p = 0; p < P; ++p) {
    out.columns.insert(out.columns.end(), cols.begin() + std::ptrdiff_t(room[p]), cols.begin() + std::ptrdiff_t(room[p] + counts[p]));
    out.values.insert(out.values.end(), vals.begin() + std::ptrdiff_t(room[p]), vals.begin() + std::ptrdiff_t(room[p] + counts[p]));
    out.offsets.push_back(out.offsets.back() + counts[p]);
  }
  return out;
}

}  // namespace cagebake
