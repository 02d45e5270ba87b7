// Baseline for the closed-form benchmark: 3D Green coordinates (Lipman, Levin & Cohen-Or
// 2008) as a straightforward scalar transcription of the survey's appendix loop, with the
// corrected GCTriInt of methods.md section 3 (the one with the log term), transcribed
// literally with acos / sin / cos / atan / log.
//
// Deliberately naive: per point, one plain loop over the cage's triangles; each triangle
// calls GCTriInt six times (nothing shared between the two faces of an edge), std:: math
// only. Only the boundary integrals themselves (valid strictly inside, away from the
// surface); no near-surface or exterior handling. It exists to be timed against, and to
// check the optimized GreenCoordinates against, not to be used.
#pragma once

#include "cagebake/grids/cage.h"

namespace cagebake::bench {

// GCTriInt(p, v1, v2, eta) of methods.md, literally. One guard beyond the printed routine
// (methods.md asks for it): a sub-triangle with p on the line of the edge (v1, v2), tested
// relatively as |e x (p - v1)| <= 1e-12 |e| |p - v1|, has zero area and returns 0.
double baselineGCTriInt(const Vec3& p, const Vec3& v1, const Vec3& v2, const Vec3& eta);

class BaselineGreen {
 public:
  explicit BaselineGreen(const Cage& cage);

  // omega[0 .. #V) and psi[0 .. #T) at x.
  void evaluate(const Vec3& x, double* omega, double* psi) const;

 private:
  const Cage& cage_;
  double epsLength_;  // the |w| > eps guard: relative to the cage diagonal
};

}  // namespace cagebake::bench
