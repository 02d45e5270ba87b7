// Writing an adaptive bake, format version 2 (docs/formats.md "Bake, version 2"): one FloatGrid
// per cage vertex and level, a MaskGrid of each level's leaf cells, cage.sdf, and version 1's
// file metadata plus the level keys. Pulls in <openvdb/openvdb.h> (through bake_file_vdb.h).
//
// Levels (docs/formats.md; the shared design of issue 15): level 0 is the bake's fine lattice
// (layout.voxelSize, sample (i, j, k) at layout.origin + voxelSize (i, j, k)); level k has
// spacing 2^k voxels, its node (I, J, K) is fine sample 2^k (I, J, K) (vertex-aligned), its
// grids the transform levelTransform(layout, k). A leaf cell (I, J, K) of level k is the cube of
// level-k nodes (I..I+1, J..J+1, K..K+1); level k stores a value at every corner of each of its
// leaf cells (hanging nodes included, with their constrained values) and at nothing else, except
// that level 0 also stores the exterior band samples as version 1 does. The runtime samples a
// point at the finest level whose cell holding it has all corners stored there.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cagebake/grids/bake_file_vdb.h"

namespace cagebake {

// One level's stored data. Coordinates in level-k index units (fine sample = 2^k x node).
struct AdaptiveBakeLevel {
  std::vector<std::array<std::int32_t, 3>> nodes;   // stored nodes, any order, no duplicates
  std::vector<float> values;                        // vertex-major: values[v * nodes.size() + n]
  std::vector<std::array<std::int32_t, 3>> leaves;  // leaf cells by smallest corner, no duplicates
};

// The grids of a version-2 bake in file order: for level k = 0, 1, ...: the weight grids
// "w.<i>_level_<k>" of every vertex i (FloatGrid, GRID_UNKNOWN, background 0, level k's transform,
// grid metadata cagebake.vertex = i, cagebake.level = k and MultiResGrid_Level = k, int64;
// |value| < pruneTolerance not stored), then "leaves_level_<k>" (MaskGrid, one active voxel
// per leaf cell at its smallest corner, cagebake.level, MultiResGrid_Level). Every grid carries
// cagebake.checksum. `vertexCount` is V; levels[k].values must hold V x nodes values.
// Throws Error(Internal, name, ...) on inconsistent input (a bug of the caller: wrong value
// count, a node off the layout or listed twice, a non-finite value, a node with every weight
// below pruneTolerance, a leaf corner that is not a stored node, more than kBakeMaxLevels
// levels); std::bad_alloc.
openvdb::GridPtrVec makeAdaptiveBakeGrids(const std::string& name, const BakeGridLayout& layout, std::size_t vertexCount,
                                          const std::vector<AdaptiveBakeLevel>& levels, double pruneTolerance);
// The grids of a partial version-2 bake (docs/farm.md "Adaptive parts"): per level the weight
// grids of vertices firstVertex..lastVertex only (named and tagged as in the whole bake, so the
// merge copies them), levels[k].values holding (lastVertex - firstVertex + 1) x nodes values,
// and "leaves_level_<k>" only when firstVertex is 0. Every node must keep one weight above the
// prune tolerance only when the range is the whole cage (a part sees only its own). Throws as
// above, and Error(Internal) for a range that is not one of 0..vertexCount-1.
openvdb::GridPtrVec makeAdaptiveBakeGrids(const std::string& name, const BakeGridLayout& layout, std::size_t vertexCount,
                                          const std::vector<AdaptiveBakeLevel>& levels, double pruneTolerance,
                                          std::size_t firstVertex, std::size_t lastVertex);

class BakeGridSpool;  // bake_grid_spool.h

// Writes a version-2 bake grid by grid: the leaf masks are built and checked (as
// makeAdaptiveBakeGrids checks them) when it is made, each weight grid when addWeights is given
// its values, and every grid is spooled to disk beside `path` at once (bake_grid_spool.h), so
// the caller may free the values and no grid stays in memory: a bake's blocks can be written as
// they are solved. write() assembles the file: the same bytes as writeAdaptiveBakeFile for the
// same values. `levels` (nodes and leaves; values not read) must outlive the writer.
// Memory: the levels' node masks while it is made, one byte per stored node, and the grids of
// one addWeights call. Disk: about the file's size beside it until write() returns.
// The file's grids, in order (the sections of the spool; a new per-vertex grid kind is one more
// section): per level k the weight grids of vertices firstVertex..lastVertex, then
// leaves_level_k (only when firstVertex is 0), then cage.sdf (likewise).
class AdaptiveBakeWriter {
 public:
  // Throws Error(Internal, path) for a range that is not one of 0..vertexCount-1, more than
  // kBakeMaxLevels levels, a node off the layout or listed twice, a leaf corner that is not a
  // stored node; Error(CannotCreate, path) when the spool cannot be created; std::bad_alloc.
  AdaptiveBakeWriter(const std::string& path, const BakeGridLayout& layout, std::size_t vertexCount,
                     const std::vector<AdaptiveBakeLevel>& levels, double pruneTolerance, std::size_t firstVertex,
                     std::size_t lastVertex);
  ~AdaptiveBakeWriter();
  // The weight grids of vertices [first, first + count) at `level`, from `values` (count x the
  // level's nodes, vertex-major, in levels[level].nodes order), built in parallel (TBB; the
  // bytes do not depend on the thread count). Each level's vertices must come in order, from
  // firstVertex with no gap. Throws Error(Internal, path) for a non-finite value or vertices out
  // of order, Error(CannotCreate, path) on a spool write error.
  void addWeights(int level, std::size_t first, std::size_t count, const float* values);
  // Writes the file atomically, as writeAdaptiveBakeFile below. Throws Error(Internal, path)
  // when a level misses vertices, a node of a whole bake kept no weight above the prune
  // tolerance, sdf is null (with vertex 0) or has another transform; Error(CannotCreate, path).
  void write(BakeMetadata meta, openvdb::FloatGrid::Ptr sdf, const BakeTrailerWriter& trailer = {});
  std::uint64_t spooledBytes() const;

 private:
  static int weightSection(int level) { return 2 * level; }
  static int leafSection(int level) { return 2 * level + 1; }
  std::string path_;
  BakeGridLayout layout_;
  std::size_t vertexCount_;
  const std::vector<AdaptiveBakeLevel>& levels_;
  double prune_;
  std::size_t first_, last_;
  std::unique_ptr<BakeGridSpool> spool_;
  std::vector<std::size_t> next_;                 // per level: the next vertex addWeights expects
  std::vector<std::vector<std::uint8_t>> kept_;  // per level and stored node: a weight >= prune
};

// Writes a version-2 bake to `path` atomically: meta (its formatVersion, levels, levelSamples and
// levelLeaves are set here from `levels`; every other field as for version 1, the layout being
// level 0's), makeAdaptiveBakeGrids, then `sdf` (cage.sdf on level 0's transform; named and
// checksummed here). The file UUID is a hash of the contents as in version 1, so equal inputs
// give bitwise-equal files. Throws what makeAdaptiveBakeGrids throws, Error(Internal, path) when
// sdf is null or has another transform, Error(CannotCreate, path) when it cannot be written.
void writeAdaptiveBakeFile(const std::string& path, BakeMetadata meta, const std::vector<AdaptiveBakeLevel>& levels,
                           openvdb::FloatGrid::Ptr sdf, double pruneTolerance);
// The same for a partial bake's range (the grids of makeAdaptiveBakeGrids' range form; cage.sdf
// only when firstVertex is 0, when sdf may be null otherwise); meta carries the cagebake.part_*
// fields (partial_bake.h).
// `trailer` (writeBakeFile's) writes the part table (runtime/harmonic_bake_file_vdb.h
// writeAdaptivePartTable) when meta.partTableVersion > 0.
void writeAdaptiveBakeFile(const std::string& path, BakeMetadata meta, const std::vector<AdaptiveBakeLevel>& levels,
                           openvdb::FloatGrid::Ptr sdf, double pruneTolerance, std::size_t firstVertex,
                           std::size_t lastVertex, const BakeTrailerWriter& trailer = {});

}  // namespace cagebake
