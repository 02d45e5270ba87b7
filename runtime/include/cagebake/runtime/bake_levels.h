// The coarse levels of an adaptive (version-2) bake as flat, OpenVDB-free tables, and the
// runtime rule that samples them (docs/runtime.md "Adaptive bakes").
//
// Level k >= 1 has spacing 2^k fine voxels; its node (I, J, K) is fine sample 2^k (I, J, K).
// Its stored nodes are grouped in blocks of 8^3 (OpenVDB leaves of the level's grids): a dense
// block directory over the level's extent (ceil(dims_k / 8) per axis: at N = 1024, level 1's is
// 64^3 entries, 1 MB) and 512 row indices per present block; one row of V floats per node.
// Level 0 is the bake's BakeSamples table itself (harmonic_bake_file.h), as for version 1.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "cagebake/grids/vec3.h"

namespace cagebake {

struct BakeSamples;

struct BakeLevel {
  int level = 0;                            // k >= 1
  std::array<std::int32_t, 3> dims{};       // nodes per axis: ((fine dims - 1) >> k) + 1
  std::array<std::int32_t, 3> blockDims{};  // ceil(dims / 8)
  std::vector<std::int32_t> blockSlot;      // dense over blockDims: slot or -1
  std::vector<std::int32_t> slotRow;        // slots x 512: the node's row or -1
  std::vector<float> rowWeights;            // rows x V (0 where pruned)
  std::size_t vertexCount = 0;
  std::int64_t leaves = 0;                  // leaf cells of this level (from its mask grid)

  std::size_t rows() const { return vertexCount ? rowWeights.size() / vertexCount : 0; }
  const float* weights(std::int64_t row) const { return rowWeights.data() + std::size_t(row) * vertexCount; }
  // The row of node (I, J, K) of this level, -1 when it is not stored or off the level.
  std::int64_t rowAt(std::int32_t i, std::int32_t j, std::int32_t k) const {
    if (i < 0 || j < 0 || k < 0 || i >= dims[0] || j >= dims[1] || k >= dims[2]) return -1;
    const std::int32_t s =
        blockSlot[std::size_t((i >> 3) + std::int64_t(blockDims[0]) * ((j >> 3) + std::int64_t(blockDims[1]) * (k >> 3)))];
    return s < 0 ? -1 : slotRow[std::size_t(s) * 512 + std::size_t(((i & 7) << 6) | ((j & 7) << 3) | (k & 7))];
  }
  std::size_t bytes() const {
    return (blockSlot.size() + slotRow.size()) * sizeof(std::int32_t) + rowWeights.size() * sizeof(float);
  }
};

// The level the runtime rule picks at x (world space): the finest level k whose level-k cell
// holding x has every corner with a non-zero trilinear weight stored at level k (all 8 for a
// point inside the cell; a point on a cell face or edge needs only the face's or edge's). With
// the layout's 2:1 balance this is the leaf cell holding x, and sampling it gives the stored
// conforming field (continuous across level interfaces). -1 when no level has such a cell
// (off the bake, or outside the cage beyond the exterior band). A version-1 bake has level 0
// only. Throws nothing.
int bakeSampleLevel(const BakeSamples& samples, const Vec3& x);

// Adds coef x the trilinear weights at x of the level bakeSampleLevel picks, divided by the sum
// of their t_c (1 to rounding), into acc[0 .. V); returns that sum, as version 1 does. When no
// level qualifies: level 0's valued corners only (detail::addTrilinearWeights), returning their
// t_c sum (< 1; 0: nothing added). On a level-0 cell, and everywhere on a version-1 bake, the
// result is bitwise detail::addTrilinearWeights's (tested). Cost: one block-directory probe per
// level from the finest down to the one picked (a fine block with no level-0 sample fails in one
// probe), then 8 rows x V multiply-adds. Thread-safe, allocation-free. levelUsed (optional) gets
// the level sampled, -1 for the level-0 fallback (version 1: 0 when every needed corner had
// weights, else -1).
double addBakeWeights(const BakeSamples& samples, const Vec3& x, double coef, double* acc, int* levelUsed = nullptr);

}  // namespace cagebake
