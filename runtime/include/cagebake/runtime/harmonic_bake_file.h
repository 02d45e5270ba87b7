// HarmonicBakeFile: a harmonic bake (.vdb, docs/formats.md "Bake") opened for sampling.
//
//   const HarmonicBakeFile bake = HarmonicBakeFile::open("ogre128.vdb");
//   // bake.metadata(): the rest cage, its fingerprint, the grid layout, the solver figures
//
// open() reads and checks the file-level metadata and the grid table (format name and version, cage, fingerprint,
// layout; grids/bake_file_vdb.h), then reads every weight grid `w.<i>` and `cage.sdf` in full
// from memory (one read per grid; BakeGridReader), checks that each is a float grid with the
// layout's transform and its checksum, and converts them into one flat, OpenVDB-free table (BakeSamples):
// the weights of every valued sample (interior samples and the exterior band) as one row of #V
// floats, plus cage.sdf at every sample near them. The OpenVDB grids are then released unless
// OpenOptions::keepGrids asks to keep them (tests, benchmarks). Sampling (binder.h) reads only
// the table: no OpenVDB header, no accessor, thread-safe and deterministic.
//
// A bake with a table section (cagebake.table, docs/formats.md "Table section": what
// `cagebake bake` writes since that section exists) is opened from it instead: the section is
// mapped read-only (its weights stay in the page cache, rowWeightsMapped), its CRC-32 blocks
// checked in parallel and its rows and slots checked against the layout and the cage; the
// grids are not decoded (keepGrids or ignoreTable decode them; both ways give the same table,
// bitwise). Its errors are DataError too ("the bake's table section ..."). The file must not be
// truncated or rewritten in place while a bake opened from it lives (cagebake writes by rename).
//
// Errors (cagebake::Error): NoInput (66) when the file cannot be opened; DataError (65) when it
// is not an OpenVDB file, not a cagebake bake, another format version, has inconsistent
// metadata, no grid offsets, a missing or mistyped grid, a grid that fails its checksum or
// whose data does not end where the grid table says, a grid with another transform or with
// values outside the layout, or an inside sample (cage.sdf < 0) without weights. std::bad_alloc
// when the table does not fit in memory (the CLI reports it as exit 69); an allocation that
// fails inside OpenVDB's decoding is a damaged length field: DataError.
//
// Version 2 (adaptive, docs/formats.md "Bake, version 2"): level 0 is read exactly as above
// from the grids w.<i>_level_0; levels 1.. become BakeSamples::coarseLevels (bake_levels.h),
// each leaves_level_<k> mask is checked (transform, tag, checksum, counts against the level
// metadata, every leaf corner stored); fine blocks covered by coarse levels only are
// kCoarseBlock. Their errors are DataError too, naming the grid or level. keepGrids keeps level
// 0's grids only.
//
// This header is OpenVDB-free; harmonic_bake_file_vdb.h gives access to the kept grids.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cagebake/grids/bake_file.h"
#include "cagebake/grids/huge_pages.h"
#include "cagebake/grids/vec3.h"
#include "cagebake/runtime/bake_levels.h"

namespace cagebake {

// Samples of a bake as flat arrays. Sample (i, j, k) (0 <= i < dims[0], ...) is at
// layout.origin + layout.voxelSize (i, j, k). Samples are grouped in blocks of 8^3, exactly
// the OpenVDB leaf nodes of the grids: block (i >> 3, j >> 3, k >> 3), local index
// 64 (i & 7) + 8 (j & 7) + (k & 7) (OpenVDB's leaf offset order).
struct BakeSamples {
  static constexpr int kBlockLog2 = 3;
  static constexpr int kBlockSide = 1 << kBlockLog2;
  static constexpr int kBlockVolume = kBlockSide * kBlockSide * kBlockSide;

  BakeGridLayout layout;
  std::size_t vertexCount = 0;
  std::array<std::int32_t, 3> blockDims{};  // ceil(dims / 8)
  // Dense over blockDims: the block's slot, or -1. Slots exist for blocks holding a valued
  // sample and for their 26 neighbours (so every trilinear cell touching a valued sample finds
  // cage.sdf at all 8 corners).
  // Version 2: kCoarseBlock for a block with no slot that lies in a coarse level's leaf cells
  // (inside the cage, far from it: sdfAt gives coarseSdf there).
  std::vector<std::int32_t> blockSlot;
  static constexpr std::int32_t kCoarseBlock = -2;
  float coarseSdf = 0.0f;              // version 2: -outsideSdf (< 0, inside)
  std::vector<BakeLevel> coarseLevels;  // version 2: levels 1 .. levels - 1; empty for version 1
  std::vector<std::int32_t> slotRow;   // slots x 512: the sample's row, or -1 (no weights)
  std::vector<float> slotSdf;          // slots x 512: cage.sdf at the sample
  float outsideSdf = 0.0f;             // cage.sdf where no slot exists (its background; > 0)
  // slots x 512: 1 when the cage surface may touch the closed cell [i, i+1] x [j, j+1] x [k, k+1]
  // of the sample (i, j, k) (conservative: a triangle's bounding box and plane meet the cell).
  // Every cell the surface touches has a slot. A cell without it lies on one side of the cage.
  std::vector<std::uint8_t> slotCellCut;

  // Rows: one per valued sample, ordered by block then local index.
  std::vector<std::int64_t> rowSample;  // flat sample index i + dims[0] (j + dims[1] k)
  // rows x vertexCount, the stored w_i (0 where pruned). Either fresh zero pages filled in
  // parallel (grids/huge_pages.h: no one-thread zeroing pass), or, for a bake with a table
  // section, that section of the file mapped read-only (no copy, no fresh page). Shared by
  // copies of BakeSamples (which keep the memory or the mapping alive).
  std::shared_ptr<const float> rowWeights;
  bool rowWeightsMapped = false;  // the file's table section (docs/formats.md "Table section")
  std::vector<std::uint8_t> rowInside;  // cage.sdf < 0 at the sample (an interior sample)

  // Inside samples with an axis neighbour that is not inside: the only candidates for the
  // nearest inside sample of a point outside (see nearestInsideRow), in a k-d tree order.
  std::vector<std::int32_t> boundaryRows;
  std::vector<std::array<std::int32_t, 3>> boundaryCoords;  // same order as boundaryRows
  std::vector<std::uint8_t> boundaryAxis;                   // k-d tree split axis per node

  // Builds boundaryRows/Coords/Axis from the rows (called by open()).
  void buildBoundary();

  std::size_t rows() const { return rowSample.size(); }
  const float* weights(std::int64_t row) const { return rowWeights.get() + std::size_t(row) * vertexCount; }

  // The row of sample (i, j, k), -1 when it has no weights or is off the grid.
  std::int64_t rowAt(std::int32_t i, std::int32_t j, std::int32_t k) const {
    const std::int64_t s = slotOf(i, j, k);
    return s < 0 ? -1 : slotRow[std::size_t(s) * kBlockVolume + localIndex(i, j, k)];
  }
  // cage.sdf at sample (i, j, k); outsideSdf off the grid and away from the valued samples
  // (coarseSdf in a version-2 block covered by coarse levels only).
  float sdfAt(std::int32_t i, std::int32_t j, std::int32_t k) const {
    const std::int64_t s = slotOf(i, j, k);
    if (s < 0) return s == kCoarseBlock ? coarseSdf : outsideSdf;
    return slotSdf[std::size_t(s) * kBlockVolume + localIndex(i, j, k)];
  }
  // Whether the cage surface may touch the cell whose smallest corner is sample (i, j, k).
  bool cellCutAt(std::int32_t i, std::int32_t j, std::int32_t k) const {
    const std::int64_t s = slotOf(i, j, k);
    return s >= 0 && slotCellCut[std::size_t(s) * kBlockVolume + localIndex(i, j, k)] != 0;
  }
  // Index-space coordinates of a row's sample.
  std::array<std::int32_t, 3> coordinates(std::int64_t row) const;

  // The nearest inside sample to a point given in index space (u = (x - origin) / voxelSize),
  // by Euclidean distance; ties go to the smaller flat sample index. -1 only when the bake has
  // no inside sample (never for a valid bake).
  std::int64_t nearestInsideRow(const Vec3& u) const;

  std::size_t bytes() const;
  std::size_t coarseBytes() const;  // of coarseLevels (included in bytes())

  static int localIndex(std::int32_t i, std::int32_t j, std::int32_t k) {
    return ((i & 7) << 6) | ((j & 7) << 3) | (k & 7);
  }
  // The slot of sample (i, j, k)'s block, -1 off the grid or where no slot exists.
  std::int64_t slotOf(std::int32_t i, std::int32_t j, std::int32_t k) const {
    if (i < 0 || j < 0 || k < 0 || i >= layout.dims[0] || j >= layout.dims[1] || k >= layout.dims[2]) return -1;
    return blockSlot[std::size_t((i >> 3) + std::int64_t(blockDims[0]) * ((j >> 3) + std::int64_t(blockDims[1]) * (k >> 3)))];
  }
};

struct BakeFileStats {
  bool table = false;                  // read from the file's table section, not decoded from the grids
  std::size_t weightGrids = 0;
  std::size_t otherGrids = 0;          // grids that are neither w.<i> nor cage.sdf (ignored)
  std::size_t weightVoxels = 0;        // active voxels over all weight grids
  std::size_t valuedSamples = 0;       // rows
  std::size_t insideSamples = 0;
  std::size_t boundarySamples = 0;
  std::size_t cutCells = 0;            // cells the cage surface may touch
  double maxSampleUnityError = 0.0;    // max over rows |sum_i w_i - 1| of the stored floats
  double secondsRead = 0.0;            // reading, decompressing and checksumming the grids (wall)
  double secondsChecksum = 0.0;        // of which checksums (with the copy of the values they are fused with), summed over the reader threads
  double secondsTable = 0.0;           // building BakeSamples
  std::vector<std::size_t> levelSamples;  // version 2: stored samples per level (level 0: valuedSamples)
};

class HarmonicBakeFile {
 public:
  struct OpenOptions {
    bool keepGrids = false;  // keep the OpenVDB grids (harmonic_bake_file_vdb.h); implies decoding them
    // Decode the weight grids even when the file has a table section (tests compare the two).
    bool ignoreTable = false;
  };

  static HarmonicBakeFile open(const std::string& path, const OpenOptions& options);
  static HarmonicBakeFile open(const std::string& path) { return open(path, OpenOptions{}); }

  const std::string& path() const;
  const BakeMetadata& metadata() const;
  const BakeGridLayout& layout() const { return metadata().layout; }
  std::size_t vertexCount() const { return metadata().cageVertices.size(); }
  const BakeSamples& samples() const;
  const BakeFileStats& stats() const;
  // Bytes held (the table; the grids too when kept).
  std::size_t bytes() const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  explicit HarmonicBakeFile(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

// What `cagebake info BAKE.vdb` prints: the metadata and the grids, read without loading the
// grids' voxels. Same errors as open().
struct BakeFileSummary {
  BakeMetadata metadata;
  struct Grid {
    std::string name;
    std::string valueType;
    std::string gridClass;
    std::int64_t activeVoxels = -1;  // from the file's grid metadata, -1 if not recorded
  };
  std::vector<Grid> grids;
  std::size_t missingWeightGrids = 0;  // w.<i> named by the metadata but absent
  bool hasSignedDistance = false;
};
BakeFileSummary describeBakeFile(const std::string& path);

// Only the file-level metadata (readBakeMetadata of grids/bake_file_vdb.h, without OpenVDB
// headers): cheap, for checks before loading the grids. Throws Error(NoInput) and
// Error(DataError) as open() does for the metadata.
BakeMetadata readHarmonicBakeMetadata(const std::string& path);

// True when the file starts with the OpenVDB magic number (whatever its name). Throws nothing
// (an unreadable file is false).
bool hasOpenVdbMagic(const std::string& path);

}  // namespace cagebake
