// Deformer: moves a bound model with a posed cage.
//
//   harmonic, mean value: x' = x + sum_i w_i (c'_i - c_i)
//       (exactly the rest model at the rest pose, whatever the discretisation error)
//   Green:                x' = sum_i omega_i c'_i + sum_j psi_j s_j n'_j
//       s_j = sqrt(|u'1|^2 |u2|^2 - 2 (u'1.u'2)(u1.u2) + |u1|^2 |u'2|^2) / (sqrt(8) area(t_j))
//       with u1, u2 the edges of rest face t_j and u'1, u'2 those of the posed face.
//
// Built once from BoundWeights (sparse rows, flat arrays); deform() is TBB-parallel over
// model points and allocation-free per point; its output does not depend on the thread count.
#pragma once

#include <vector>

#include "cagebake/grids/weights.h"

namespace cagebake {

class Deformer {
 public:
  explicit Deformer(const BoundWeights& weights);

  // posed: #V posed cage vertices (same topology as the rest cage). out: #P points.
  void deform(const std::vector<Vec3>& posed, std::vector<Vec3>& out) const;

  // Per-face s_j n'_j for a posed cage (Green only; exposed for tests).
  std::vector<Vec3> scaledPosedNormals(const std::vector<Vec3>& posed) const;

 private:
  const BoundWeights& weights_;
};

}  // namespace cagebake
