// The OpenVDB grids of an opened bake, when HarmonicBakeFile::OpenOptions::keepGrids was set
// (tests compare the flat table with them; the benchmark samples them directly as a baseline).
// Pulls in <openvdb/openvdb.h>: include it only where OpenVDB types are needed.
#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>
#include <iosfwd>
#include <vector>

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
