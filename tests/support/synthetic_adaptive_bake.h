// A synthetic adaptive (version-2) bake for tests and benchmarks: a graded 2:1-balanced layout
// over a box, fine near the box's surface and coarser inside, holding known data per "vertex".
//
// Fine lattice: dims D^3, sample (i, j, k) at origin + h (i, j, k). The leaves tile the box
// [a, b]^3 (fine index units, a = margin, b = a + boxCells): a cell of level l is a leaf when its
// distance to the box boundary (min over axes of lo - a, b - hi) is >= l x band, else it is
// split, down to level 0; the coarsest level is levels - 1 (and see islands). band >= 2^(levels-1) keeps every
// pair of leaves that touch within one level (checked by balanced()). Level 0 also stores the
// exterior band: fine samples outside [a, b]^3 within 2 voxels. The cage (for the metadata and
// bind) is the box [a - 1/2, b + 1/2]^3 in world space: a cube (8 vertices) or an octagonal
// prism inscribed in it (16 vertices), so no sample lies on the cage.
//
// Data: Linear - vertex v holds f_v(x), linear in x, with sum_v f_v = 1 (vertex 0 = X, 1 = Y,
// 2 = Z with X = (x - x0) / (x1 - x0) over the cage's box, then random linear functions, the
// last 1 - the others), at every stored node. Random - a random value per vertex at every free
// node, every hanging node the trilinear interpolation of the coarser leaf whose face or edge
// holds it (the conforming field; its sampling is continuous across level interfaces).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "cagebake/grids/adaptive_bake_file_vdb.h"
#include "cagebake/grids/bake_file.h"
#include "cagebake/grids/vec3.h"

namespace cagebake::testing {

struct SyntheticAdaptiveSpec {
  int levels = 3;
  int boxCells = 48;   // fine voxels along the box side (a multiple of 2^(levels-1))
  int margin = 8;      // a (a multiple of 2^(levels-1), >= 3)
  int band = 4;        // fine voxels per level of the grading
  bool prism = false;  // 16-vertex octagonal prism cage instead of the 8-vertex cube
  bool random = false; // Random data instead of Linear
  // Also split some deep coarsest cells once (islands of level levels - 2 in level levels - 1):
  // there a coarser cell has all its corners stored without being a leaf, which only the
  // runtime rule's finest-first order samples right.
  bool islands = true;
  double voxelSize = 0.05;
  Vec3 origin{0.1, -0.2, 0.3};
  unsigned seed = 7;
};

struct SyntheticAdaptiveBake {
  SyntheticAdaptiveSpec spec;
  BakeMetadata meta;                        // everything but the level fields (the writer sets them)
  std::vector<AdaptiveBakeLevel> levels;
  // Leaf cells per level: packed level-index coordinates (pack()).
  std::vector<std::unordered_map<std::uint64_t, int>> leafSet;
  // Node values per level: packed coordinates -> node index in levels[l].nodes.
  std::vector<std::unordered_map<std::uint64_t, std::int64_t>> nodeIndex;
  std::vector<std::array<double, 4>> linear;  // Linear: f_v(x) = c0 + c1 x + c2 y + c3 z (world)

  std::size_t vertexCount() const { return meta.cageVertices.size(); }
  static std::uint64_t pack(std::int64_t i, std::int64_t j, std::int64_t k) {
    return std::uint64_t(i) | (std::uint64_t(j) << 21) | (std::uint64_t(k) << 42);
  }
  // The stored value of vertex v at node (I, J, K) of level l (the node must be stored).
  float value(int l, std::int32_t i, std::int32_t j, std::int32_t k, std::size_t v) const;
  // The reference field at x: the leaf holding x (finest level first, in floor's cell), trilinear
  // over its stored corners; false when no leaf holds x. level gets the leaf's level.
  bool reference(const Vec3& x, double* out, int* level = nullptr) const;
  // Every pair of leaves that share a face, edge or vertex differs by at most one level.
  bool balanced() const;
  std::size_t storedSamples() const;
  // cage.sdf: exact signed distance to the cage's box within 3 voxels, the interior flood-filled.
  openvdb::FloatGrid::Ptr signedDistance() const;
  void write(const std::string& path, double pruneTolerance = 1e-9) const;
};

SyntheticAdaptiveBake makeSyntheticAdaptiveBake(const SyntheticAdaptiveSpec& spec);

}  // namespace cagebake::testing
