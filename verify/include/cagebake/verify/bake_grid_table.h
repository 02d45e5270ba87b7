// BakeGridTable: every value a bake (.vdb, docs/formats.md "Bake") stores, in flat arrays,
// for `cagebake verify` (docs/verify.md). OpenVDB-free; loadBakeGrids is the only function
// that touches OpenVDB (src/bake_grid_table.cpp).
//
//   const BakeGridTable t = loadBakeGrids("cube.vdb");
//   for (std::int64_t r = 0; r < t.rows(); ++r)
//     if (t.rowInside[r]) { const float* w = t.row(r); ... w[0 .. V) ... }
//
// Index space: sample (i, j, k), 0 <= i < dims[0] etc., is at world position
// origin + voxelSize (i, j, k) (OpenVDB index coordinate (i, j, k)); its flat index is
// i + dims[0] (j + dims[1] k).
//
// Rows: one per sample that is an interior sample (cage.sdf < 0 there) or where any weight
// grid stores a value (the exterior band), in increasing flat index. A row holds the stored w_i
// of every cage vertex (0 where a grid stores nothing: pruned). An interior sample that no
// grid stores gets a row of zeros (the checks then see sum w = 0 there).
//
// Memory: 5 bytes per grid sample (dims product) plus 4 V + 9 bytes per row.
//
// Version 2 (adaptive, docs/formats.md "Bake, version 2"): the rows above are level 0's, read
// from the grids w.<i>_level_0; an interior fine sample that lies in (or on) a coarse level's
// leaf cell and that level 0 does not store gets no row (the coarse level holds the field
// there). Levels 1.. are `coarse` (BakeLevelTable: rows over their stored nodes, and their leaf
// cells from leaves_level_<k>), 4 V + 17 bytes per stored node plus 8 bytes per leaf cell.
//
// Errors (cagebake::Error): NoInput (66) when the file cannot be opened; DataError (65) when
// it is not an OpenVDB file or not a cagebake bake, the metadata is inconsistent (including a
// stored cage that does not match its fingerprint), a grid w.<i> or cage.sdf is missing or not a
// float grid, a grid's transform is not the layout's, a grid fails its checksum, or a grid stores
// values outside the layout's samples. Version 2 also: a level's grid w.<i>_level_<k> or
// leaves_level_<k> missing, mistyped, with another transform than the level's, failing its
// checksum or storing values off the level; a leaf cell with a corner its level does not store.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cagebake/grids/bake_file.h"
#include "cagebake/grids/vec3.h"

namespace cagebake {

struct BakeSamples;  // runtime/harmonic_bake_file.h

// One coarse level k >= 1 of a version-2 bake: node (I, J, K) of the level is fine sample
// 2^k (I, J, K) (world origin + voxelSize 2^k (I, J, K)). Keys pack (I, J, K) as
// I + 2^21 J + 2^42 K, so increasing key is the fine lattice's flat order.
struct BakeLevelTable {
  int level = 1;
  std::array<std::int32_t, 3> dims{};        // nodes per axis: ((fine dims - 1) >> k) + 1
  std::vector<std::uint64_t> nodeKeys;       // rows: stored nodes (any weight grid), increasing
  std::vector<std::uint8_t> rowInside;       // rows: 1 where cage.sdf < 0 at the node
  std::vector<float> weights;                // rows x V: stored w_i (0 where pruned)
  std::vector<std::uint64_t> leafKeys;       // leaf cells by smallest corner, increasing
  std::size_t vertexCount = 0;

  static std::uint64_t key(std::int64_t i, std::int64_t j, std::int64_t k) {
    return std::uint64_t(i) | (std::uint64_t(j) << 21) | (std::uint64_t(k) << 42);
  }
  static std::array<std::int32_t, 3> unpack(std::uint64_t key) {
    return {std::int32_t(key & 0x1fffff), std::int32_t((key >> 21) & 0x1fffff), std::int32_t(key >> 42)};
  }
  std::int64_t rows() const { return std::int64_t(nodeKeys.size()); }
  const float* row(std::int64_t r) const { return weights.data() + std::size_t(r) * vertexCount; }
  // The row of node (I, J, K), -1 when it is not stored or off the level.
  std::int64_t rowAt(std::int32_t i, std::int32_t j, std::int32_t k) const;
  bool isLeaf(std::int32_t i, std::int32_t j, std::int32_t k) const;
  // The fine sample coordinates of a row's node.
  std::array<std::int32_t, 3> fineCoordinates(std::int64_t r) const {
    auto c = unpack(nodeKeys[std::size_t(r)]);
    for (auto& x : c) x <<= level;
    return c;
  }
};

struct BakeGridTable {
  std::string path;
  BakeMetadata metadata;
  std::size_t vertexCount = 0;  // V

  std::vector<std::int32_t> rowOfSample;  // dims product: the sample's row, or -1
  std::vector<std::int64_t> rowSample;    // rows: flat sample index, increasing
  std::vector<std::uint8_t> rowInside;    // rows: 1 at interior samples (cage.sdf < 0)
  std::vector<float> weights;             // rows x V: stored w_i, row-major
  std::vector<std::size_t> activeVoxels;  // V: values stored by grid w.<i>
  std::size_t insideSamples = 0;
  std::size_t insideWithoutWeights = 0;   // interior samples no weight grid stores (nor a coarse level covers)
  std::vector<BakeLevelTable> coarse;     // version 2: levels 1 .. levels - 1 (empty for version 1)
  std::size_t coveredSamples = 0;         // version 2: interior fine samples left to the coarse levels
  // With BakeGridLoadOptions::gridSamples, on a version-1 bake with a table section: the
  // runtime's table as its grids give it (bakeSamplesOfRows, runtime/harmonic_bake_file_vdb.h),
  // built from these rows, for comparing the section with (bitwise what HarmonicBakeFile::open
  // with ignoreTable builds, without decoding the grids again). Null otherwise.
  std::shared_ptr<const BakeSamples> gridSamples;

  int levels() const { return 1 + int(coarse.size()); }

  std::int64_t rows() const { return std::int64_t(rowSample.size()); }
  const float* row(std::int64_t r) const { return weights.data() + std::size_t(r) * vertexCount; }
  const BakeGridLayout& layout() const { return metadata.layout; }

  std::int64_t flatIndex(std::int32_t i, std::int32_t j, std::int32_t k) const {
    const auto& d = metadata.layout.dims;
    return i + std::int64_t(d[0]) * (j + std::int64_t(d[1]) * k);
  }
  // The row of sample (i, j, k); -1 off the grid or where nothing is stored.
  std::int64_t rowAt(std::int32_t i, std::int32_t j, std::int32_t k) const {
    const auto& d = metadata.layout.dims;
    if (i < 0 || j < 0 || k < 0 || i >= d[0] || j >= d[1] || k >= d[2]) return -1;
    return rowOfSample[std::size_t(flatIndex(i, j, k))];
  }
  std::array<std::int32_t, 3> coordinates(std::int64_t sample) const {
    const auto c = metadata.layout.index().ijk(sample);
    return {std::int32_t(c[0]), std::int32_t(c[1]), std::int32_t(c[2])};
  }
  Vec3 position(std::int64_t sample) const {
    const auto c = coordinates(sample);
    const auto& l = metadata.layout;
    return {l.origin.x + l.voxelSize * c[0], l.origin.y + l.voxelSize * c[1], l.origin.z + l.voxelSize * c[2]};
  }
};

struct BakeGridLoadOptions {
  bool gridSamples = false;  // also build BakeGridTable::gridSamples (a table-section bake only)
};

// gridSamples adds the runtime table's errors (runtime/harmonic_bake_file_vdb.h
// bakeSamplesOfRows: DataError for an inside sample without weights) and its memory: the
// weights once more (4 V bytes per valued sample) plus its slots (5 bytes per slot sample).
BakeGridTable loadBakeGrids(const std::string& path, const BakeGridLoadOptions& options);
inline BakeGridTable loadBakeGrids(const std::string& path) { return loadBakeGrids(path, BakeGridLoadOptions{}); }
// Only the file-level metadata (grids/bake_file_vdb.h readBakeMetadata, without OpenVDB headers):
// cheap, for checks before loading the grids. Same errors.
BakeMetadata loadBakeMetadata(const std::string& path);

// True when the file starts with OpenVDB's magic number (whatever its name); false when it
// cannot be read.
bool startsWithOpenVdbMagic(const std::string& path);

}  // namespace cagebake
