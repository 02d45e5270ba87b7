// The adaptive bake's layout (docs/harmonic.md "Adaptive levels"): which leaf cell of which level
// covers each part of the domain. Pure C++ on flat sorted arrays; no OpenVDB.
//
// Index space (coord/adaptive_design.md). The fine lattice is the bake's sample lattice: sample
// (i, j, k), all >= 0, unit spacing, dims[0] x dims[1] x dims[2] samples. Level l has spacing 2^l:
// level-l node (I, J, K) is fine sample 2^l (I, J, K) (vertex-aligned). A level-l *cell* (I, J, K)
// is the cube with corners level-l nodes (I..I+1, J..J+1, K..K+1); a fine cell (level 0) exists
// for 0 <= i < dims[0] - 1 etc.
//
// Padding. Nothing is padded or stored beyond the box: a coarse cell that sticks out of the box
// (the box need not be a multiple of 2^l) can never be a leaf, because the outermost samples are
// Outside, so every fine cell near the box's faces is a boundary cell and every coarse cell holding
// one is refined. Coarse cells and nodes are addressed past dims (coordinates up to
// ((dims - 1) >> l) + 1 at level l) only by the multigrid's merged levels (composite_prolongation.h).
//
// Leaves. The leaves of all levels tile the *active* region (the fine cells with at least one
// Unknown corner) without overlap, and
//   (a) every fine cell within bandWidth fine voxels (Chebyshev distance between cells) of a
//       boundary cell is a level-0 leaf; a boundary cell is an active cell with a non-Unknown corner
//       or with a cut edge between two Unknown samples (a wall thinner than a voxel); so no leaf of
//       level >= 1 has a non-Unknown sample or a cut anywhere in its closure;
//   (b) level l >= 1 is allowed only at more than t_{l-1} fine voxels from every boundary cell,
//       t_0 = bandWidth, t_l = max(t_{l-1} + levelWidth 2^l, ceil(levelGrowth t_{l-1})) (each
//       level at least levelWidth cells thick before the next coarser one; 0: as thin as 2:1
//       balance allows; levelGrowth 4: cell size ~ sqrt(distance), the mu = 1/2 grading toward
//       the whole surface, whose hat-function kinks make the field rough as 1/distance);
//   (c) every fine cell inside a demand box is covered by a leaf of level <= that box's maxLevel;
//   (d) levels are < maxLevels;
//   (e) 2:1 vertex balance: two leaves that share a face, an edge or a vertex differ by at most
//       one level;
//   (f) with thinCells K > 0, level l >= 1 only where the cage is at least K level-l cells thick:
//       every fine cell of a level-l leaf lies on axis *chords* (the runs of non-boundary active
//       fine cells between two boundary cells along x, along y and along z) of at least K 2^l
//       fine cells each. A chord is at most sqrt(3) x the true thickness of a slanted slab, so
//       the rule is exact for axis-aligned parts and weaker, not stronger, for slanted ones.
// (b) is applied to whole cells: a level-l cell is refined when any fine cell of it is within
// t_{l-1} (per axis, exactly); (e) refines every cell that touches a refined finer cell, which is
// sufficient for balance and close to, not provably, the fewest extra refinements.
// Construction is bottom-up over the refined sets R_l (level-l cells that must not be leaves):
//   R_l = dilate_{ceil(t_{l-1} / 2^l)}(S >> l) u parents(dilate_1(R_{l-1})) u demand_l u thin_l,
// (thin_l: the level-l cells holding a fine cell of a chord shorter than K 2^l),
// (S the boundary cells, dilation in level-l cells, Chebyshev), then leaves_l = the active,
// unrefined children of R_{l+1} (all unrefined active cells at the top level). The second term is
// what makes the result 2:1 balanced: a level-l cell touching a refined level-(l-1) cell is refined.
//
// Determinism: every set is a sorted vector of packed keys; the output is a function of the input
// alone (no dependence on thread count).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "cagebake/bake/laplace_system.h"
#include "sample_blocks.h"

namespace cagebake::harmonic {

// Packed cell or node key: x | y << 21 | z << 42 (each coordinate in [0, 2^21)). Sorting keys
// sorts by (z, y, x), i.e. by LaplaceSystem's flat sample index at level 0.
constexpr int kKeyBits = 21;
constexpr std::uint64_t kKeyMask = (std::uint64_t(1) << kKeyBits) - 1;
inline std::uint64_t packKey(std::int64_t x, std::int64_t y, std::int64_t z) {
  return std::uint64_t(x) | (std::uint64_t(y) << kKeyBits) | (std::uint64_t(z) << (2 * kKeyBits));
}
inline std::int32_t keyX(std::uint64_t k) { return std::int32_t(k & kKeyMask); }
inline std::int32_t keyY(std::uint64_t k) { return std::int32_t((k >> kKeyBits) & kKeyMask); }
inline std::int32_t keyZ(std::uint64_t k) { return std::int32_t(k >> (2 * kKeyBits)); }

// A sparse set of cells or nodes of one level: sorted unique keys and a row table over (y, z)
// (the keys of row (y, z) are [rowStart[y + extent[1] z], rowStart[... + 1])), so lookups cost a
// binary search within one row. Coordinates lie in [0, extent).
struct SparseCells {
  std::array<std::int32_t, 3> extent{};
  std::vector<std::uint64_t> keys;       // sorted, unique
  std::vector<std::int64_t> rowStart;    // extent[1] * extent[2] + 1

  std::int64_t size() const { return std::int64_t(keys.size()); }
  // Index of (x, y, z) in keys, or -1 (also for coordinates outside the extent).
  std::int64_t find(std::int64_t x, std::int64_t y, std::int64_t z) const;
  bool contains(std::int64_t x, std::int64_t y, std::int64_t z) const { return find(x, y, z) >= 0; }
  // Takes sorted unique keys inside the extent. Throws std::invalid_argument otherwise.
  static SparseCells fromSortedKeys(std::array<std::int32_t, 3> extent, std::vector<std::uint64_t> keys);
};

// Coordinate bound (exclusive) of level-l cells and nodes for a fine lattice of `dims` samples.
std::array<std::int32_t, 3> levelExtent(const std::array<std::int32_t, 3>& dims, int level);

// Fine cells lo..hi (inclusive, fine cell indices) must be covered by leaves of level <= maxLevel.
struct LevelDemand {
  std::array<std::int32_t, 3> lo{}, hi{};
  std::int32_t maxLevel = 0;
};

struct AdaptiveLayoutOptions {
  int maxLevels = 4;   // 1: every active cell is a level-0 leaf (the uniform bake's cells)
  int bandWidth = 4;   // (a), fine voxels; >= 1
  int levelWidth = 0;  // (b), cells of each level
  double levelGrowth = 0.0;  // (b), t_l >= levelGrowth t_{l-1}; 0 (or <= 1): not used
  std::vector<LevelDemand> demand;  // (c)
  int thinCells = 0;  // (f), level-l cells across the thinnest chord; 0: not used; in [0, 64]
};

struct AdaptiveLayout {
  std::array<std::int32_t, 3> dims{};  // fine samples per axis
  std::vector<SparseCells> leaves;     // [level], level-l cell keys; size maxLevels (some may be empty)
  std::int64_t boundaryCells = 0;      // |S|

  int levels() const { return int(leaves.size()); }
  std::int64_t leafCount() const;
};

// Builds the layout from the voxeliser's classes (dense, LaplaceSystem's flat order) and cuts
// (input.cuts; their theta and rows are not used here, only which segments are cut). Throws
// std::invalid_argument for dims <= 1 or a class array of the wrong size, maxLevels outside
// [1, 16], bandWidth < 1, levelWidth < 0, levelGrowth or thinCells outside [0, 64], a demand box with lo > hi
// or maxLevel < 0, or dims too large for the keys (>= 2^21 - 2^maxLevels).
AdaptiveLayout buildAdaptiveLayout(const LaplaceSystemInput& input, const AdaptiveLayoutOptions& options);
// The same on a class view (sample_blocks.h): with BlockClasses only the cells near surface blocks
// are scanned for boundary cells (the same set: a boundary cell has a corner in a surface block).
AdaptiveLayout buildAdaptiveLayout(const SystemInputView& input, const AdaptiveLayoutOptions& options);

// Demand boxes grading the layout toward line segments (re-entrant edges, in fine index
// coordinates): level l is allowed only at distance r >= c 2^(l / (1 - mu)) fine voxels from a
// segment (cell size ~ r^(1 - mu); mu = 1/2: r >= c 4^l, each coarser level's tube 4x wider).
// Tubes are covered by cubes along the segment (a superset of the exact tube). Throws
// std::invalid_argument for c <= 0 or mu outside [0, 1).
std::vector<LevelDemand> gradedSegmentDemand(const std::vector<std::array<std::array<double, 3>, 2>>& segments,
                                             double c, double mu, int maxLevels);

// The axis chords of rule (f): runs of `length` fine cells starting at fine cell `start` along
// `axis`, each between two boundary cells and made of active, non-boundary cells (the cage's
// interior; runs across the exterior are left out), for every run shorter than maxLength, in
// (axis, key) order. For tests and the layout; cost ~ the boundary cells.
struct AxisChord {
  std::uint64_t start = 0;  // packKey of the run's first fine cell
  std::int32_t length = 0;  // fine cells
  std::int8_t axis = 0;
};
std::vector<AxisChord> interiorChords(const SystemInputView& input, std::int64_t maxLength);

// Number of leaf pairs that touch (share a face, edge or vertex) and differ by more than one
// level; 0 for every layout buildAdaptiveLayout makes. For tests; cost ~ the leaves' surfaces.
std::int64_t countBalanceViolations(const AdaptiveLayout& layout);

// The leaf holding fine cell (i, j, k): its level, or -1 when no leaf covers it.
int leafLevelOfFineCell(const AdaptiveLayout& layout, std::int64_t i, std::int64_t j, std::int64_t k);

}  // namespace cagebake::harmonic
