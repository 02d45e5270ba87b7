// What limiting a bound model's influences costs: the distance between the deformation with the
// limited weights and with the full ones, over a set of poses (docs/export.md).
//
//   max = max over poses and points |x'_K - x'_full| / L,   rms = sqrt(mean of the squares) / L
//
// with L the rest cage's diagonal and x' = x + sum_i w_i (c'_i - c_i) (deformer.h).
#pragma once

#include <vector>

#include "cagebake/grids/weights.h"

namespace cagebake {

struct TruncationCost {
  double maxRelative = 0.0;
  double rmsRelative = 0.0;
  std::size_t poses = 0;
};

// full: harmonic or mean value weights; limited: the same model's rows after the limit (any
// weights over the same cage); poses: each #V posed cage vertices. Throws
// std::invalid_argument for a Green bind, mismatched rows or poses.
TruncationCost truncationCost(const BoundWeights& full, const SparseRows& limited,
                              const std::vector<std::vector<Vec3>>& poses);

// Per model point, the largest |x'_K - x'_full| over the poses (world units). Throws as above.
std::vector<double> pointTruncationErrors(const BoundWeights& full, const SparseRows& limited,
                                          const std::vector<std::vector<Vec3>>& poses);

// Row p of `a` where errorA[p] <= errorB[p], else row p of `b` (same row count).
SparseRows pickRows(const SparseRows& a, const std::vector<double>& errorA, const SparseRows& b,
                    const std::vector<double>& errorB);

// The pose used when none is given: every rest cage vertex c moved by
//   d(c) = 0.05 L (sin(2 pi u_y), sin(2 pi u_z), sin(2 pi u_x)),  u = (c - lo) / L,
// lo the cage's bounding-box corner and L its diagonal: smooth, not affine (an affine pose would
// hide what linear precision buys).
std::vector<Vec3> truncationTestPose(const std::vector<Vec3>& restCage, const std::vector<Triangle>& triangles);

}  // namespace cagebake
