// Deformer: moves a bound model with a posed cage.
//
//   harmonic, mean value: x' = x + sum_i w_i (c'_i - c_i)
//       (exactly the rest model at the rest pose, whatever the discretisation error)
//   Green:                x' = sum_i omega_i c'_i + sum_j psi_j s_j n'_j
//       s_j = sqrt(|u'1|^2 |u2|^2 - 2 (u'1.u'2)(u1.u2) + |u1|^2 |u'2|^2) / (sqrt(8) area(t_j))
//       with u1, u2 the edges of rest face t_j and u'1, u'2 those of the posed face.
//
// Inputs: BoundWeights (sparse rows, flat arrays; #P model points, #V rest cage vertices, #T
// cage triangles) and #V posed cage vertices in the same order, world units. Output: #P points.
// TBB-parallel over model points and allocation-free per point; the output does not depend on
// the thread count.
//
// deformModel() is the one-off form. A Deformer owns or shares the weights it was built from
// (a shared_ptr), so one built from a temporary stays valid:
//   const Deformer d(readWeightsFile("ogre.cbw"));   // owns them
//   d.deform(posed, out);
#pragma once

#include <memory>
#include <vector>

#include "cagebake/grids/weights.h"

namespace cagebake {

// Deforms `weights`' model by `posed` into `out` (resized to #P). Throws std::invalid_argument
// when posed does not have #V vertices or the weights' rows do not match the model's points
// (readWeightsFile's files always match).
void deformModel(const BoundWeights& weights, const std::vector<Vec3>& posed, std::vector<Vec3>& out);

// Per-face s_j n'_j of a posed cage (Green's face terms; exposed for tests). #T vectors.
// Throws std::invalid_argument when posed does not have as many vertices as `rest`.
std::vector<Vec3> scaledPosedNormals(const std::vector<Vec3>& rest, const std::vector<Triangle>& triangles,
                                     const std::vector<Vec3>& posed);

class Deformer {
 public:
  // Takes the weights over (pass std::move(w) to avoid a copy). Throws std::invalid_argument
  // when the weights' rows do not match the model's points.
  explicit Deformer(BoundWeights weights);
  // Shares them (no copy). Throws std::invalid_argument for a null pointer or rows that do not
  // match the model's points.
  explicit Deformer(std::shared_ptr<const BoundWeights> weights);

  // posed: #V posed cage vertices (same topology as the rest cage). out: #P points.
  // Throws std::invalid_argument when posed does not have #V vertices.
  void deform(const std::vector<Vec3>& posed, std::vector<Vec3>& out) const;

  // Per-face s_j n'_j for a posed cage (Green only; exposed for tests). Throws as deform().
  std::vector<Vec3> scaledPosedNormals(const std::vector<Vec3>& posed) const;

  const BoundWeights& weights() const { return *weights_; }

 private:
  std::shared_ptr<const BoundWeights> weights_;
};

}  // namespace cagebake
