// The samples a bake stores values for: the interior (Unknown and Dirichlet samples of the
// Laplace system) and an exterior band within `width` voxels (Chebyshev distance) of it, so that
// trilinear sampling is valid up to and across the cage surface (methods.md section 1,
// docs/harmonic.md "Exterior band").
//
// Band values extrapolate linearly, so a linear function's values are reproduced exactly and
// weights that sum to 1 inside still sum to 1 on the band:
//  - pass 1, band samples with a cut axis neighbour A inside (cut at theta from A, value g):
//    the ghost value u_A + (g - u_A) / theta of each cut, averaged with weights theta (a cut
//    close to A extrapolates the solver's error by 1/theta, so it counts less); used when the
//    thetas sum to >= kMinGhostWeight;
//  - pass 2, samples beside a wall thinner than a voxel whose two sides face opposite ways
//    (WallCut::opposite: a thin plate, spike or sliver): the wall value described below, first,
//    so that the line passes extrapolate from it instead of from the inside samples, which lie
//    on one side of the wall or nowhere near it (weights -3 ... 6 at points inside oblique
//    sub-voxel plates);
//  - passes 2.., the rest: along each of the 26 directions d with the two samples E + d and
//    E + 2d already valued, 2 u(E + d) - u(E + 2d), averaged over the directions that have them
//    (kMaxLinePasses rounds: chained averages amplify errors across a front, ~x1.4 per round);
//  - then, for the other samples beside a wall thinner than a voxel (an axis segment to an
//    exterior neighbour crossing the cage twice, e.g. clipping a convex corner), the line through the two crossings' exact boundary
//    values extended to E (no solver error; amplification <= kMaxWallAmplification): near a
//    thin plate's rim the reach below extrapolated over 10-20 samples into weights of +-27;
//  - then one reach pass for samples further out (the corners of cells the cage clips near a
//    sharp tip can lie many samples beyond the last inside one): along each direction, the
//    first two consecutive samples A = E + m d, B = E + (m + 1) d valued by the passes above,
//    (m + 1) u(A) - m u(B), averaged over the directions with the smallest m. Reading only
//    earlier passes, it amplifies their errors by at most 2m + 1, never compounding.
//  - then, for samples still without a value, the pass-1 ghost values whose thetas summed to
//    [kMinThinGhostWeight, kMinGhostWeight) (beside a feature thinner than half a voxel every
//    cut is close to its inside sample; a point inside the cage between A and the cut weights E
//    by <= theta, which offsets the 1 / theta);
//  - then plane passes (kMaxPlanePasses): over the pairs of perpendicular axis directions d1, d2
//    with E + d1, E + d2 and E + d1 + d2 valued earlier, u(E + d1) + u(E + d2) - u(E + d1 + d2)
//    (a parallelogram's fourth corner: linear-exact, errors x3), averaged: the diagonal corners
//    beside a single line or layer of inside samples, in a feature thinner than half a voxel,
//    that no two-sample line reaches;
//  - last passes, band samples still without a value (the ring two samples out of a feature
//    thinner than half a voxel): the mean of the valued 26 neighbours. This keeps sum w = 1 but
//    not linear precision (counted in averagedBand).
#pragma once

#include <cstdint>
#include <vector>

#include "cagebake/bake/laplace_system.h"

namespace cagebake::harmonic {

enum class ValuedKind : std::uint8_t { Unknown = 0, Dirichlet = 1, Band = 2 };

// An axis segment from an exterior sample to its exterior neighbour that crosses the cage at
// least twice (a wall thinner than a voxel): the two crossings nearest the sample, at theta1 <
// theta2 from it, with their boundary value rows (cage_voxelizer.h, wallCuts).
struct WallCut {
  std::int64_t sample;
  double theta1, theta2;
  std::int32_t row1, row2;
  // The two crossings' faces point roughly opposite ways (normals' cosine below
  // kMaxOppositeWallCosine): the two sides of one thin plate or spike, not two faces of a convex
  // corner that the segment clips.
  bool opposite = false;
};

constexpr double kMaxOppositeWallCosine = -0.5;

// What the band passes did (one struct, so that the planner keeps them in one place).
struct BandCounts {
  std::int64_t bandSamples = 0;      // band samples with a value
  std::int64_t wallBand = 0;         // of which from two crossings of a sub-voxel wall
  std::int64_t thinGhostBand = 0;    // of which by ghost values with thetas summing below ValuedSamples::kMinGhostWeight
  std::int64_t planeBand = 0;        // of which by parallelogram completion
  std::int64_t averagedBand = 0;     // of which by the neighbour mean (no linear precision)
  std::int64_t unresolvedBand = 0;   // band samples left without one
  int passes = 0;
};

struct ValuedSamples : BandCounts {
  static constexpr double kMinGhostWeight = 0.25;
  // The thin-ghost pass's floor: its values carry A's error x 1 / theta (<= 100 here), which a
  // point of a cell the cage surface cuts obliquely need not offset.
  static constexpr double kMinThinGhostWeight = 0.01;
  static constexpr int kMaxLinePasses = 4;
  static constexpr int kMaxReach = 32;  // samples walked along a direction in the reach pass
  static constexpr int kMaxPlanePasses = 2;
  // Wall terms extrapolate exact boundary values by this factor at most (see WallTerm).
  static constexpr double kMaxWallAmplification = 16.0;

  std::vector<std::int64_t> samples;  // sorted flat sample indices
  std::vector<ValuedKind> kind;
  // Unknown: its unknown index; Dirichlet: its boundary value row; Band: its recipe index.
  std::vector<std::int32_t> source;

  // Band recipes in evaluation order. Ghost terms are (valued index of A, theta, value row);
  // line terms (valued index of A = E + m d, valued index of E + (m + 1) d, m): value
  // (m + 1) u(A) - m u(B), m = 1 in the line passes.
  // Plane terms (valued indices of E + d1, E + d2, E + d1 + d2): u(a) + u(b) - u(c).
  // Wall terms (boundary rows of the two crossings, a = theta1 / (theta2 - theta1)):
  // (1 + a) g1 - a g2, the line through the two surface points extended to E.
  enum class RecipeKind : std::uint8_t { Ghost, Line, Mean, Plane, Wall };
  struct Recipe {
    std::int32_t target;     // valued index
    std::int32_t termBegin;  // into ghostTerms (Ghost), lineTerms (Line, Mean: far = -1), planeTerms or wallTerms
    std::int32_t termEnd;
    RecipeKind kind;
  };
  struct GhostTerm {
    std::int32_t inside;
    double theta;
    std::int32_t row;
  };
  struct LineTerm {
    std::int32_t near, far;
    std::int32_t steps = 1;  // m
  };
  std::vector<Recipe> recipes;
  std::vector<GhostTerm> ghostTerms;
  std::vector<LineTerm> lineTerms;
  struct PlaneTerm {
    std::int32_t a, b, c;
  };
  std::vector<PlaneTerm> planeTerms;
  struct WallTerm {
    std::int32_t row1, row2;
    double a;
  };
  std::vector<WallTerm> wallTerms;

  std::size_t size() const { return samples.size(); }
  std::size_t bytes() const;

  // Values of every valued sample for the columns [firstColumn, firstColumn + lanes): x is the
  // solution (#U x lanes, row-major), out is size() x lanes, row-major.
  void evaluate(const LaplaceSystem& system, const BoundaryValues& values, std::int32_t firstColumn, int lanes,
                const double* x, double* out) const;
};

// Plans the band for `system`, whose cuts (as passed to buildLaplaceSystem) are `cuts`. The
// band is every exterior sample within `width` of an inside one plus, when given, every sample
// marked in `alsoValued` (one byte per sample: surfaceCellCorners, the corners of the cells the
// cage clips, which trilinear sampling inside the cage reads even far from any inside sample).
// `walls` (optional): the sub-voxel walls beside exterior samples, for the wall pass.
// Throws std::invalid_argument when alsoValued is not one byte per sample. Deterministic
// (independent of the thread count). Implemented by bake/src/band_planner.h, one member per pass.
ValuedSamples planValuedSamples(const LaplaceSystem& system, const std::vector<Cut>& cuts, int width = 2,
                                const std::vector<std::uint8_t>* alsoValued = nullptr,
                                const std::vector<WallCut>* walls = nullptr);

}  // namespace cagebake::harmonic
