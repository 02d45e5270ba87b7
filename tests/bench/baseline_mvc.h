// Baseline for the closed-form benchmark: mean value coordinates (Ju, Schaefer & Warren
// 2005) as a straightforward scalar transcription of the survey's appendix pseudocode
// (/work/shared/seed/cage_based_deformations_survey.txt), with the corrections of
// methods.md section 2: totalW accumulates (+=), a point on a vertex returns that
// vertex's unit weight, and the on-triangle case uses sin(theta_i) d_{i-1} d_{i+1}.
//
// Deliberately naive: one plain loop over the cage's triangles per point, nothing shared
// between triangles (each triangle recomputes its chord lengths and angles), theta from
// 2 asin(l/2) as printed, std:: math only. It exists to be timed against, and to check the
// optimized MeanValueCoordinates against, not to be used.
#pragma once

#include "cagebake/grids/cage.h"

namespace cagebake::bench {

class BaselineMeanValue {
 public:
  explicit BaselineMeanValue(const Cage& cage);

  // Normalized weights of every cage vertex at x into lambda[0 .. #V).
  void evaluate(const Vec3& x, double* lambda) const;

 private:
  const Cage& cage_;
  double epsLength_;  // on-vertex test: relative to the cage diagonal
};

}  // namespace cagebake::bench
