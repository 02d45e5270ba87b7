// The OpenVDB grids of an opened bake, when HarmonicBakeFile::OpenOptions::keepGrids was set
// (tests compare the flat table with them; the benchmark samples them directly as a baseline).
// Pulls in <openvdb/openvdb.h>: include it only where OpenVDB types are needed.
#pragma once

#include <openvdb/openvdb.h>

#include <vector>

#include "cagebake/runtime/harmonic_bake_file.h"

namespace cagebake {

// Weight grids in vertex order, then cage.sdf. Empty vectors / null when the grids were not kept.
const std::vector<openvdb::FloatGrid::ConstPtr>& bakeWeightGrids(const HarmonicBakeFile& bake);
openvdb::FloatGrid::ConstPtr bakeSignedDistanceGrid(const HarmonicBakeFile& bake);

}  // namespace cagebake
