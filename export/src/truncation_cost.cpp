// The cost of an influence limit over poses (truncation_cost.h).
#include "cagebake/export/truncation_cost.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "cagebake/runtime/deformer.h"

namespace cagebake {

namespace {

// `full` with its vertex weights replaced by `limited`.
BoundWeights withRows(const BoundWeights& full, const SparseRows& limited) {
  if (full.method == WeightMethod::Green) throw std::invalid_argument("truncationCost: Green coordinates are not a skin");
  if (limited.rows() != full.vertexWeights.rows()) throw std::invalid_argument("truncationCost: one row per point");
  BoundWeights cut;
  cut.method = full.method;
  cut.cageVertices = full.cageVertices;
  cut.cageTriangles = full.cageTriangles;
  cut.model.points = full.model.points;
  cut.vertexWeights = limited;
  cut.faceWeights.offsets.assign(limited.rows() + 1, 0);
  cut.pointFlags = full.pointFlags;
  return cut;
}

}  // namespace

std::vector<double> pointTruncationErrors(const BoundWeights& full, const SparseRows& limited,
                                          const std::vector<std::vector<Vec3>>& poses) {
  const BoundWeights cut = withRows(full, limited);
  std::vector<double> error(limited.rows(), 0.0);
  std::vector<Vec3> a, b;
  for (const auto& pose : poses) {
    deformModel(full, pose, a);
    deformModel(cut, pose, b);
    for (std::size_t p = 0; p < a.size(); ++p) error[p] = std::max(error[p], norm(a[p] - b[p]));
  }
  return error;
}

SparseRows pickRows(const SparseRows& a, const std::vector<double>& errorA, const SparseRows& b,
                    const std::vector<double>& errorB) {
  if (a.rows() != b.rows() || errorA.size() != a.rows() || errorB.size() != b.rows())
    throw std::invalid_argument("pickRows: rows and errors must match");
  SparseRows out;
  for (std::size_t p = 0; p < a.rows(); ++p) {
    const SparseRows& from = errorA[p] <= errorB[p] ? a : b;
    for (auto e = from.offsets[p]; e < from.offsets[p + 1]; ++e) {
      out.columns.push_back(from.columns[e]);
      out.values.push_back(from.values[e]);
    }
    out.offsets.push_back(out.values.size());
  }
  return out;
}

TruncationCost truncationCost(const BoundWeights& full, const SparseRows& limited,
                              const std::vector<std::vector<Vec3>>& poses) {
  const BoundWeights cut = withRows(full, limited);
  const double L = referencedBounds(full.cageVertices, full.cageTriangles).diagonal();
  TruncationCost cost;
  double sumSquares = 0.0;
  std::size_t count = 0;
  std::vector<Vec3> a, b;
  for (const auto& pose : poses) {
    deformModel(full, pose, a);
    deformModel(cut, pose, b);
    for (std::size_t p = 0; p < a.size(); ++p) {
      const double d = norm(a[p] - b[p]);
      cost.maxRelative = std::max(cost.maxRelative, d);
      sumSquares += d * d;
    }
    count += a.size();
  }
  cost.poses = poses.size();
  cost.maxRelative /= L;
  cost.rmsRelative = count ? std::sqrt(sumSquares / double(count)) / L : 0.0;
  return cost;
}

std::vector<Vec3> truncationTestPose(const std::vector<Vec3>& rest, const std::vector<Triangle>& triangles) {
  const Bounds box = referencedBounds(rest, triangles);
  const double L = box.diagonal(), twoPi = 2.0 * M_PI;
  std::vector<Vec3> posed(rest.size());
  for (std::size_t i = 0; i < rest.size(); ++i) {
    const Vec3 u = (1.0 / L) * (rest[i] - box.lo);
    posed[i] = rest[i] + 0.05 * L * Vec3{std::sin(twoPi * u.y), std::sin(twoPi * u.z), std::sin(twoPi * u.x)};
  }
  return posed;
}

}  // namespace cagebake
