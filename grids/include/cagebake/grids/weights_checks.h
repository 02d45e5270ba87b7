// Numerical checks of bound weights at the model's own rest points, against the rest cage
// stored with them: partition of unity and linear precision (reproduction of the point).
//
//   unity error  = max_p |sum_i w_i(p) - 1|
//   linear error = max_p |sum_i w_i(p) c_i (+ sum_j psi_j(p) n_j for Green) - p| / diagonal
//
// Used by `bind` (reported) and `verify` (thresholded).
#pragma once

#include <cstddef>

#include "cagebake/grids/weights.h"

namespace cagebake {

struct WeightChecks {
  double maxUnityError = 0.0;
  double maxLinearError = 0.0;  // relative to the rest cage's bounding-box diagonal
  std::size_t worstUnityPoint = 0, worstLinearPoint = 0;
  double minWeight = 0.0, maxWeight = 0.0;
  std::size_t nonFinite = 0;    // weights that are NaN or infinite (must be 0)
  std::size_t flaggedOutside = 0;
  std::size_t flaggedNearSurface = 0;
  // The linear error over the points without the kPointExtended flag (harmonic: the points
  // inside the cage; an outside policy need not reproduce its points).
  double maxLinearErrorUnextended = 0.0;
  std::size_t worstLinearUnextendedPoint = 0;
};

WeightChecks checkWeights(const BoundWeights& weights);

}  // namespace cagebake
