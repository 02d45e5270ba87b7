// Reading and writing bake files with OpenVDB (docs/formats.md, "Bake"). Include this only
// where OpenVDB types are needed: it pulls in <openvdb/openvdb.h>.
#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>
#include <exception>
#include <string>

#include "cagebake/grids/bake_file.h"

namespace cagebake {

// Calls openvdb::initialize() once (thread-safe).
void initializeOpenVdb();

// Scale voxelSize, translation origin: index (i, j, k) is sample (i, j, k).
openvdb::math::Transform::Ptr bakeTransform(const BakeGridLayout& layout);

// The weight grid of one cage vertex: values at the listed samples (flat indices of the
// layout's dims, sorted), stored as float, |value| < pruneTolerance left inactive.
openvdb::FloatGrid::Ptr makeWeightGrid(const BakeGridLayout& layout, std::size_t vertex, std::size_t vertexCount,
                                       const std::int64_t* samples, const double* values, std::size_t count,
                                       double pruneTolerance);

// Checksum of a grid's active values (coordinates, values, tile extents, in the tree's own
// iteration order): OpenVDB files carry none, so a flipped bit in compressed grid data would
// otherwise go unnoticed. Stored by the writer as grid metadata "cagebake.checksum".
std::uint64_t gridChecksum(const openvdb::FloatGrid& grid);
void setGridChecksum(openvdb::FloatGrid& grid);
// Throws Error(DataError, path, "grid <name> fails its checksum ...") when the stored checksum
// is missing or differs.
void checkGridChecksum(const std::string& path, const openvdb::FloatGrid& grid);

// Writes the grids and the metadata to `path` atomically (temporary file + rename).
// Throws Error(CannotCreate, path, ...) when it cannot be written.
void writeBakeFile(const std::string& path, const BakeMetadata& meta, const openvdb::GridPtrVec& grids);

// Reads and checks the file-level metadata (format name and version, cage, layout) with
// cagebake's own strict parser of the OpenVDB header and metadata (every length checked against
// the file; OpenVDB itself reads nothing), so a damaged or hostile file is refused before any
// grid is touched. Throws Error(NoInput) when the file cannot be opened, Error(DataError) when
// it is empty, truncated, not an OpenVDB file (222..224), has no cagebake metadata, another
// format version, or inconsistent metadata (the cage is checked against its fingerprint).
BakeMetadata readBakeMetadata(const std::string& path);
// The same from an opened file's metadata map.
BakeMetadata parseBakeMetadata(const std::string& path, const openvdb::MetaMap& meta);

// Why OpenVDB could not read a file, for a one-line message: its exception text with bytes
// outside printable ASCII escaped and cut at 200 characters; std::bad_alloc (a damaged length
// field makes OpenVDB allocate gigabytes) said in words.
std::string describeReadFailure(const std::exception& e);
// For a catch block around OpenVDB's reading of `path`: rethrows the current exception when a
// thread could not start (out of resources, exit 69, not a damaged file), else throws
// Error(DataError, path, what + ": " + describeReadFailure(e)).
[[noreturn]] void throwReadFailure(const std::string& path, const std::string& what, const std::exception& e);

}  // namespace cagebake
