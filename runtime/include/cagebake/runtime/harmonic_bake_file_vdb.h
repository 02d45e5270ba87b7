// The OpenVDB grids of an opened bake, when HarmonicBakeFile::OpenOptions::keepGrids was set
// (tests compare the flat table with them; the benchmark samples them directly as a baseline).
// Pulls in <openvdb/openvdb.h>: include it only where OpenVDB types are needed.
#pragma once

#include <openvdb/openvdb.h>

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

}  // namespace cagebake
