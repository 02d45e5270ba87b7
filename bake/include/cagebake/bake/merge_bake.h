// cagebake merge: partial bakes (partial_bake.h) into the whole bake, bitwise the file one
// `cagebake bake` with the same options writes (docs/farm.md).
//
//   const MergeResult r = mergePartialBakes({"part0.vdb", "part1.vdb"}, "bake.vdb");
#pragma once

#include <string>
#include <vector>

#include "cagebake/grids/bake_file.h"

namespace cagebake {

struct MergeResult {
  BakeMetadata metadata;              // what was written
  std::vector<std::string> warnings;  // the accuracy check failed, written because of --allow-inexact
  int cageVertices = 0;
  double secondsRead = 0.0, secondsWrite = 0.0;
  // Wall and process-CPU seconds of each phase, in order (index, check, fold, grids, table, seal;
  // docs/farm.md "Where a farm bake's time goes").
  struct Phase {
    std::string name;
    double wall = 0.0, cpu = 0.0;
  };
  std::vector<Phase> phases;
};

// Checks, in this order, then writes `output` atomically:
//   - every part is a partial bake, undamaged (strict metadata, every grid's checksum, the check
//     sums' hash) and holds exactly the grids of its range (and cage.sdf when it holds vertex 0);
//   - every part belongs to the first part's bake (cagebake.part_bake, cage, layout, solver
//     figures of the grid);
//   - the ranges cover the cage's vertices exactly once;
//   - the whole bake's accuracy check (|sum w - 1| <= tolerance, |sum w v - x| <= 10 tolerance x
//     diagonal at interior samples), unless the parts were baked with --allow-inexact.
// Throws Error(DataError, part, ...) naming the part and its vertex range for a foreign, damaged,
// overlapping or whole-bake file, or for vertices no part holds; Error(NoInput, part) for an
// unreadable part; Error(CheckFailed, part) for a failed accuracy check; Error(Usage, output)
// unless it ends in .vdb; Error(CannotCreate, output). Nothing is written on any failure.
MergeResult mergePartialBakes(const std::vector<std::string>& parts, const std::string& output);

// What `verify` and `info` check of one partial bake: its metadata (strict), every grid's
// checksum, the check sums' hash, that it holds exactly its range's grids, and its vertices'
// residuals against the file's residual target. Throws Error(DataError, path) for a damaged or
// incomplete part or a whole bake, Error(NoInput, path) for an unreadable one.
struct PartialBakeCheck {
  BakeMetadata metadata;        // partChecks emptied
  std::size_t grids = 0;        // weight grids (and cage.sdf) read and checksummed
  std::size_t checkBlocks = 0;  // blocks with check sums
  double maxResidual = 0.0;     // over the range
  std::int64_t worstVertex = -1;
  std::vector<std::int64_t> unconverged;  // vertices of the range over the residual target
};
PartialBakeCheck checkPartialBake(const std::string& path);

}  // namespace cagebake
