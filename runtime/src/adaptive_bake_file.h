// Opening a version-2 (adaptive) bake: the coarse levels beside version 1's level-0 table
// (harmonic_bake_file.cpp reads level 0 exactly as a version-1 bake, from the grids
// "w.<i>_level_0"; this adds levels 1.. and the leaf masks). Private to the runtime; OpenVDB.
#pragma once

#include <openvdb/openvdb.h>

#include <string>
#include <vector>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/runtime/harmonic_bake_file.h"

namespace cagebake::detail {

struct CoarseLevels {
  std::vector<BakeLevel> levels;                    // levels 1 .. L-1
  std::vector<openvdb::MaskGrid::Ptr> leafMasks;    // levels 0 .. L-1, level index space
  std::vector<openvdb::MaskGrid::ConstAccessor> accessors;  // of leafMasks[1..], for covers()
  std::size_t weightVoxels = 0;                     // active voxels of the coarse weight grids
  // Whether fine sample c lies in (or on the boundary of) a leaf cell of a level >= 1.
  bool covers(const openvdb::Coord& c) const;
};

// Every grid name a version-2 bake holds (weights of every level, leaf masks, cage.sdf).
std::vector<std::string> adaptiveGridNames(const BakeMetadata& meta);

// Reads and checks levels 1 .. L-1 (each weight grid: float, its level's transform, checksum,
// values inside the level; cagebake.level_<k>_samples = the union of its active voxels) and
// every level's leaf mask (MaskGrid, level transform, checksum; each leaf's 8 corners stored at
// its level for k >= 1). Throws Error(DataError, path, ...) naming the grid or the level.
CoarseLevels readCoarseLevels(const std::string& path, const BakeMetadata& meta, const BakeFileIndex& index,
                              const BakeGridReader& reader);

// After level 0's table is built: checks level 0's counts and leaf corners, marks the fine
// blocks covered by coarse leaves only (BakeSamples::kCoarseBlock) and moves the levels into
// `samples`. Throws Error(DataError, path, ...).
void finishAdaptive(const std::string& path, const BakeMetadata& meta, CoarseLevels& coarse, BakeSamples& samples,
                    BakeFileStats& stats);

}  // namespace cagebake::detail
