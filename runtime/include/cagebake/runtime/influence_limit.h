// Limiting a weights row to K influences (engines' skin limits, `bind --max-influences`,
// `export --max-influences`): which K weights to keep and what values to give them.
//
//   InfluenceChoice::Auto (the default): Fit where the cage has at least
//   kAutoFitVerticesPerInfluence * K vertices, else Largest (resolveInfluenceChoice). Measured on
//   the four qmvc models with their posed cages at K = 4, 8, 16 (docs/export.md): never worse
//   than Largest there, and the Fit's gain where the cage is large (Ogre, 118 vertices: 1.95x at
//   K = 8); on cages of 8-12 vertices at K = 4, 8 the Fit is up to 3.6x worse than Largest.
//   A per-vertex choice by a test pose, by |w - a|_1 or by |w - a|_2 was not (docs/export.md).
//   InfluenceChoice::Fit: the support S is the K largest weights (ties: the
//   smaller vertex index); on S the weights solve the small convex QP
//
//       minimise   |sum_{i in S} w_i c_i - x|^2 / L^2  +  mu |w - w0|^2
//       subject to sum_i w_i = 1,  w_i >= 0
//
//   with c_i the rest cage vertices, x the rest point, L the rest cage's diagonal,
//   w0 = a_S / sum a_S the renormalised kept weights and mu = kFitCloseness. The first term is
//   linear precision (an affine cage motion moves x exactly when it is 0, which needs x in the
//   convex hull of S); the second keeps the weights near the bound ones, which carry the
//   non-affine part of the deformation. Solved exactly by a primal active-set method on S
//   (Eigen, at most kMaxFitInfluences unknowns, no allocation). Entries the QP sets to 0 are
//   dropped, so a row may come out with fewer than K entries.
//   InfluenceChoice::Largest: the K largest |a_i|, renormalised (w = a_S / sum a_S): the rest
//   pose and rigid translations stay exact, linear precision does not.
//
// Both: a row with at most K entries is returned unchanged; sum w = 1 to rounding; Fit gives
// w >= 0. Measured on the Ogre (128 bake, its posed cage) against the full weights: Fit cuts the
// max error of Largest by 2.1x at K = 8 (docs/export.md, tests/bench/influence_limit_bench.py).
// A row's result depends only on that row, the point and the cage (deterministic, bitwise
// the same for any thread count).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cagebake/grids/weights.h"

namespace cagebake {

enum class InfluenceChoice { Fit, Largest, Auto };

// Auto's rule: Fit when the cage has at least this many vertices per kept influence.
constexpr int kAutoFitVerticesPerInfluence = 4;

// Fit or Largest: `choice` itself unless it is Auto, then Fit when cageVertices >=
// kAutoFitVerticesPerInfluence * K, else Largest.
InfluenceChoice resolveInfluenceChoice(InfluenceChoice choice, std::size_t cageVertices, int K);

// "fit", "largest", "auto" (the CLI's and Python's names). Throws std::invalid_argument for
// another name.
InfluenceChoice influenceChoiceNamed(const std::string& name);
const char* influenceChoiceName(InfluenceChoice choice);

// The QP's closeness weight mu (chosen on the Ogre at K = 4, 8, 16: docs/export.md).
constexpr double kFitCloseness = 3e-3;
// Fit refits at most this many weights; a larger K keeps the largest, renormalised.
constexpr int kMaxFitInfluences = 64;

// Reusable scratch for limitRowInfluences (one per thread).
struct InfluenceLimitWorkspace {
  std::vector<std::uint32_t> order;  // grown to the longest row seen
};

// Limits one row (cols[0..n) increasing, vals[0..n)) to at most K >= 1 entries, written to
// outCols / outVals (room for min(n, K); columns increasing; they may be cols / vals: in
// place). Auto is resolved with cage.size(). cage: the rest cage vertices the columns index; x: the rest point; lengthScale: L above (> 0). Returns the entry count.
// Throws std::invalid_argument for K < 1 or a non-positive lengthScale.
std::size_t limitRowInfluences(const std::vector<Vec3>& cage, double lengthScale, const Vec3& x,
                               const std::uint32_t* cols, const double* vals, std::size_t n, int K,
                               InfluenceChoice choice, std::uint32_t* outCols, double* outVals,
                               InfluenceLimitWorkspace& workspace);

// Every row of `weights.vertexWeights` limited as above (the model's rest points as x, the rest
// cage's diagonal as L). TBB-parallel over rows. Throws as limitRowInfluences.
SparseRows limitInfluences(const BoundWeights& weights, int K, InfluenceChoice choice = InfluenceChoice::Auto);

}  // namespace cagebake
