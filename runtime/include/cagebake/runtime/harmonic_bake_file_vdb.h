// The OpenVDB grids of an opened bake, when HarmonicBakeFile::OpenOptions::keepGrids was set
// (tests compare the flat table with them; the benchmark samples them directly as a baseline).
// Pulls in <openvdb/openvdb.h>: include it only where OpenVDB types are needed.
#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/runtime/harmonic_bake_file.h"

namespace cagebake {

// Weight grids in vertex order, then cage.sdf. Empty vectors / null when the grids were not kept.
const std::vector<openvdb::FloatGrid::ConstPtr>& bakeWeightGrids(const HarmonicBakeFile& bake);
openvdb::FloatGrid::ConstPtr bakeSignedDistanceGrid(const HarmonicBakeFile& bake);

// The table section (docs/formats.md "Table section") of a version-1 bake whose grids are
// `grids` (w.<i> for every cage vertex of `meta`, and cage.sdf): BakeSamples exactly as
// HarmonicBakeFile::open builds it from those grids, written to `os` at its next 4096-byte
// boundary. It is writeBakeFile's trailer (grids/bake_file_vdb.h) for a bake whose
// meta.tableVersion is kBakeTableVersion. Throws Error(Internal) when a grid is missing,
// std::bad_alloc.
void writeBakeTable(std::ostream& os, const BakeMetadata& meta, const openvdb::GridPtrVec& grids);

// --- Partial bakes' part tables (docs/farm.md "Part table") ---

namespace detail {
struct PartTableView;
}

// A partial bake's trailer (grids/bake_file_vdb.h BakeTrailerWriter): the active values of its
// weight grids `grids` (its range's w.<i>, any order; cage.sdf is skipped) as the table build
// takes them, and a CRC-32 of the bytes of every grid of `written` (the part's file so far,
// read back). Throws Error(Internal) when a grid of the range is missing, what
// readBakeFileIndex throws for `written`, std::bad_alloc.
void writeBakePartTable(std::ostream& os, const std::string& written, const BakeMetadata& meta,
                        const openvdb::GridPtrVec& grids);
// A version-2 part's trailer (docs/farm.md "Adaptive parts"): the same part table with the
// CRC-32 of every grid of `written` and no weight values (a version-2 bake has no table section,
// so the merge needs only the checksums to copy the grids' bytes). Throws what readBakeFileIndex
// throws for `written`, Error(CannotCreate) when it cannot be read back, std::bad_alloc.
void writeAdaptivePartTable(std::ostream& os, const std::string& written, const BakeMetadata& meta);

// A partial bake (metadata.partTableVersion > 0) mapped whole, its part table checked: footer,
// sizes against the file, its grid table and its range, every MiB's CRC-32 (in parallel), leaf
// blocks inside the layout. Throws Error(DataError, path, ...) for a missing, truncated or
// damaged part table, Error(NoInput, path) when it cannot be read.
class BakePartTable {
 public:
  BakePartTable(const std::string& path, const BakeFileIndex& index);
  // The file's bytes (valid while this object lives).
  const char* bytes() const;
  // Whether index.grids[entry]'s bytes [descriptorOffset, endOffset) have the CRC-32 recorded
  // when the part was written (false: a damaged file).
  bool gridIntact(std::size_t entry) const;
  std::shared_ptr<const detail::PartTableView> view;
  const BakeFileIndex* index = nullptr;
};

// The whole bake's table section from its parts' tables and cage.sdf: byte for byte what
// writeBakeTable writes for the parts' grids together. `parts` cover every cage vertex of
// `meta` once, in vertex order. Throws Error(Internal) when they do not, std::bad_alloc.
void writeBakeTableFromParts(std::ostream& os, const BakeMetadata& meta, const std::vector<const BakePartTable*>& parts,
                             const openvdb::FloatGrid& sdf);

// The valued samples of a version-1 bake's weight grids, decoded by someone else (verify's
// BakeGridTable): `rows` rows of samples (flat index i + dims[0] (j + dims[1] k), increasing) and
// their rows x vertexCount stored weights (0 where a grid stores nothing); `valued` (optional)
// marks the rows any weight grid stores, the others are skipped.
struct BakeSampleRows {
  std::size_t rows = 0;
  std::size_t vertexCount = 0;
  const std::int64_t* sample = nullptr;
  const float* weights = nullptr;
  const std::uint8_t* valued = nullptr;
};

// BakeSamples exactly as HarmonicBakeFile::open builds it from the grids (OpenOptions::
// ignoreTable: bitwise the same arrays), from those rows and the bake's cage.sdf grid: so that
// a reader holding the decoded weights compares the table section without decoding the grids a
// second time. Nothing is checked that the grids' reader checks (types, transforms, checksums:
// the caller's); the table is: Error(DataError) naming `path` when an inside sample (cage.sdf < 0)
// near the valued ones has no weights, when no sample is inside or cage.sdf's background is not
// positive. std::bad_alloc. Cost: one copy of the weights, plus open()'s table build.
BakeSamples bakeSamplesOfRows(const std::string& path, const BakeMetadata& meta, const BakeSampleRows& rows,
                              const openvdb::FloatGrid& sdf);

}  // namespace cagebake
