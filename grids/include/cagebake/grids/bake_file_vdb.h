// Reading and writing bake files with OpenVDB (docs/formats.md, "Bake"). Include this only
// where OpenVDB types are needed: it pulls in <openvdb/openvdb.h>.
#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>
#include <exception>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "cagebake/grids/bake_file.h"
#include "cagebake/grids/huge_pages.h"

namespace cagebake {

// Calls openvdb::initialize() once (thread-safe). Throws what OpenVDB's initialisation throws
// (nothing in practice but std::bad_alloc).
void initializeOpenVdb();

// Scale voxelSize, translation origin: index (i, j, k) is sample (i, j, k). Throws
// openvdb::ArithmeticError for a voxel size OpenVDB refuses (writeHarmonicBake checks first).
openvdb::math::Transform::Ptr bakeTransform(const BakeGridLayout& layout);

// The weight grid of one cage vertex: values at the listed samples (flat indices of the
// layout's dims, sorted), stored as float, |value| < pruneTolerance left inactive. Throws
// std::bad_alloc only.
openvdb::FloatGrid::Ptr makeWeightGrid(const BakeGridLayout& layout, std::size_t vertex, std::size_t vertexCount,
                                       const std::int64_t* samples, const double* values, std::size_t count,
                                       double pruneTolerance);

// Checksum of a grid's active values (coordinates, values, tile extents, in the tree's own
// iteration order): OpenVDB files carry none, so a flipped bit in compressed grid data would
// otherwise go unnoticed. Stored by the writer as grid metadata "cagebake.checksum".
// gridChecksum and setGridChecksum throw nothing but std::bad_alloc.
std::uint64_t gridChecksum(const openvdb::FloatGrid& grid);
void setGridChecksum(openvdb::FloatGrid& grid);
// Throws Error(DataError, path, "grid <name> fails its checksum ...") when the stored checksum
// is missing or differs.
void checkGridChecksum(const std::string& path, const openvdb::FloatGrid& grid);
// The pieces of checkGridChecksum, for a reader that hashes the values while it copies them
// (one pass instead of two): the stored checksum (Error(DataError) when it is missing), and the
// error for a grid whose values hash to another value.
std::uint64_t storedGridChecksum(const std::string& path, const openvdb::FloatGrid& grid);
[[noreturn]] void throwGridChecksumMismatch(const std::string& path, const openvdb::FloatGrid& grid);

// The running hash of gridChecksum: value() once per active voxel in the tree's order, then
// finish(). A grid with active tiles adds their extents (gridChecksum handles those).
class GridChecksum {
 public:
  void value(std::int32_t x, std::int32_t y, std::int32_t z, float v) {
    std::uint32_t bits;
    static_assert(sizeof bits == sizeof v);
    __builtin_memcpy(&bits, &v, 4);
    mix(std::uint64_t(std::uint32_t(x)) | (std::uint64_t(std::uint32_t(y)) << 32));
    mix(std::uint64_t(std::uint32_t(z)) | (std::uint64_t(bits) << 32));
    ++count_;
  }
  void mix(std::uint64_t word) {  // two 64-bit mixing rounds per value
    h_ ^= word;
    h_ *= 0x9e3779b97f4a7c15ull;
    h_ ^= h_ >> 29;
  }
  std::uint64_t finish() {
    mix(count_);
    return h_;
  }

 private:
  std::uint64_t h_ = 0x84222325cbf29ce4ull;
  std::uint64_t count_ = 0;
};

// Version 2 (adaptive): level k's transform, the layout's with scale voxelSize 2^k and the same
// translation (level-k index (I, J, K) is fine sample (2^k I, 2^k J, 2^k K): vertex-aligned, as
// tools::MultiResGrid). Throws what bakeTransform throws.
openvdb::math::Transform::Ptr levelTransform(const BakeGridLayout& layout, int level);
// The same checksum scheme for the leaf-cell mask grids of version 2 (value word 1.0f).
std::uint64_t gridChecksum(const openvdb::MaskGrid& grid);
void setGridChecksum(openvdb::MaskGrid& grid);
void checkGridChecksum(const std::string& path, const openvdb::MaskGrid& grid);

// Writes bytes after the last grid (the table section, runtime/harmonic_bake_file_vdb.h); may
// throw, which writeBakeFile lets through (nothing is left behind). `written` is the path of the
// file being written, flushed up to the stream's position (a trailer may read the grids back).
using BakeTrailerWriter = std::function<void(std::ostream& os, const std::string& written)>;

// Writes the grids and the metadata to `path` atomically (temporary file + rename), then
// `trailer` (if given) after the last grid; the metadata gets cagebake.table when
// meta.tableVersion > 0 and a trailer is given (which must then write that section).
// Throws Error(CannotCreate, path, ...) when it cannot be written (nothing is left behind).
void writeBakeFile(const std::string& path, const BakeMetadata& meta, const openvdb::GridPtrVec& grids,
                   const BakeTrailerWriter& trailer = {});

// Reads and checks the file-level metadata (format name and version, cage, layout) with
// cagebake's own strict parser of the OpenVDB header and metadata (every length checked against
// the file; OpenVDB itself reads nothing), so a damaged or hostile file is refused before any
// grid is touched. Throws Error(NoInput) when the file cannot be opened, Error(DataError) when
// it is empty, truncated, not an OpenVDB file (222..224), has no cagebake metadata, a format
// version other than 1 and 2, or inconsistent metadata (the cage is checked against its
// fingerprint; version 2: cagebake.levels in 1..kBakeMaxLevels and every level's counts present).
BakeMetadata readBakeMetadata(const std::string& path);
// The same from an opened file's metadata map. Throws Error(DataError) as readBakeMetadata.
BakeMetadata parseBakeMetadata(const std::string& path, const openvdb::MetaMap& meta);

// One grid of the file's grid table: its descriptor starts at descriptorOffset, the grid itself
// (compression flags, metadata, transform, topology, buffers) spans [gridOffset, endOffset).
struct BakeGridEntry {
  std::string name;            // the unique name, as stored
  std::string type;            // e.g. "Tree_float_5_4_3" ("_HalfFloat" appended for half floats)
  std::string instanceParent;  // empty unless the grid shares another grid's tree
  std::uint64_t descriptorOffset = 0, gridOffset = 0, endOffset = 0;
};
struct BakeFileIndex {
  BakeMetadata metadata;
  std::vector<BakeGridEntry> grids;  // in file order
  std::uint64_t fileBytes = 0;
};
// One grid of another bake file, copied byte for byte: `bytes` holds that file's bytes
// [entry.descriptorOffset, entry.endOffset) (its descriptor and its grid), `source` names it.
struct CopiedGrid {
  const char* bytes = nullptr;
  BakeGridEntry entry;
  std::string source;
};
// writeBakeFile for grids given as their stored bytes (merge, docs/farm.md): the same file
// writeBakeFile writes for the decoded grids, in `grids` order (the grid bytes hold no file
// offset; only the descriptors' offsets move). The caller has checked the bytes. Throws
// Error(CannotCreate, path, ...) when it cannot be written, Error(DataError, source) when a
// grid's stored offsets disagree with its entry; nothing is left behind.
void writeBakeFileCopyingGrids(const std::string& path, const BakeMetadata& meta, const std::vector<CopiedGrid>& grids,
                               const BakeTrailerWriter& trailer = {});

class BakeGridSpool;  // bake_grid_spool.h
// writeBakeFile for grids spooled to disk as they were built (bake_grid_spool.h): the same file
// writeBakeFile writes for those grids in the spool's order, without holding them. Throws
// Error(CannotCreate, path, ...) when it cannot be written (nothing is left behind).
void writeBakeFileFromSpool(const std::string& path, const BakeMetadata& meta, BakeGridSpool& spool,
                            const BakeTrailerWriter& trailer = {});

// readBakeMetadata plus the grid table it checks on the way (one pass over the header, no grid
// read). Throws what readBakeMetadata throws, and Error(DataError) for a file without grid
// offsets (cagebake always writes them).
BakeFileIndex readBakeFileIndex(const std::string& path);

// Reads single grids of an indexed bake from memory: a grid's bytes come in one read into the
// caller's Scratch and OpenVDB's archive reader decodes them from there, so no per-leaf seek or
// read reaches the kernel (with io::File every leaf costs an lseek and a read). Concurrent read()
// calls are safe, each with its own Scratch (an io::File is not).
class BakeGridReader {
 public:
  // Opens `path`, whose readBakeFileIndex is `index`. Throws Error(NoInput, path) when the file
  // cannot be opened, Error(DataError, path) when its OpenVDB header cannot be read.
  BakeGridReader(const std::string& path, const BakeFileIndex& index);
  ~BakeGridReader();
  BakeGridReader(const BakeGridReader&) = delete;
  BakeGridReader& operator=(const BakeGridReader&) = delete;

  // A reusable byte buffer (grows to the largest grid read with it, never shrinks; on huge
  // pages, grids/huge_pages.h). reserve() returns room for `bytes`, its contents undefined.
  class Scratch {
   public:
    char* reserve(std::size_t bytes);
   private:
    std::vector<char, detail::ZeroPageAllocator<char>> bytes_;
  };

  // Grid `entry` of the index, fully loaded. Throws Error(DataError, path) when it is an
  // instance of another grid, of a type OpenVDB does not know, cannot be decoded, or its data
  // does not end where the grid table says (damaged file); Error(NoInput, path) on a read error.
  openvdb::GridBase::Ptr read(std::size_t entry, Scratch& scratch) const;
  const std::vector<BakeGridEntry>& grids() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Why OpenVDB could not read a file, for a one-line message: its exception text with bytes
// outside printable ASCII escaped and cut at 200 characters; std::bad_alloc (a damaged length
// field makes OpenVDB allocate gigabytes) said in words. Throws nothing but std::bad_alloc.
std::string describeReadFailure(const std::exception& e);
// For a catch block around OpenVDB's reading of `path`: rethrows the current exception when a
// thread could not start (out of resources, exit 69, not a damaged file), else throws
// Error(DataError, path, what + ": " + describeReadFailure(e)).
[[noreturn]] void throwReadFailure(const std::string& path, const std::string& what, const std::exception& e);

}  // namespace cagebake
