// `cagebake verify` on version-2 (adaptive) bakes: the runtime's sampling across level
// interfaces (docs/verify.md "Adaptive bakes"). The stored-value checks of every level are in
// cagebake/verify/bake_checks.h; these sample through the runtime (HarmonicBakeFile), as bind does.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <vector>

#include "cagebake/grids/cage.h"
#include "cagebake/runtime/harmonic_bake_file.h"
#include "cagebake/verify/bake_checks.h"

namespace cagebake::cli {

struct RuntimeProbeFigures {
  // Pairs of points 1e-7 fine voxel either side of a coarse leaf's face (interfaceProbes), each
  // sampled with addBakeWeights: max |w_i(x+) - w_i(x-)| over every pair; the pairs the runtime
  // samples at two different levels are counted (the level interfaces proper).
  std::size_t pairs = 0, pairsAcrossLevels = 0;
  double maxJump = 0.0;
  Vec3 worstPoint;
  int worstLevels[2] = {0, 0};
  // Points bound with bindHarmonicPoints (threshold 0, outside deferred): within a fine voxel of
  // the interface probes, and uniform random points inside the cage (fixed seed).
  std::vector<Vec3> points;
  ModelFigures bound;  // measureModel over `points` with bind's rows
  // The raw runtime weights (addBakeWeights, before bind's normalising and its surface blend)
  // at the points more than a fine voxel inside the cage.
  std::size_t deepPoints = 0;
  double rawMaxUnityError = 0.0, rawMaxLinearError = 0.0;  // linear relative to the diagonal
  std::size_t rawWorstPoint = 0;
};

// Deterministic for a given bake (fixed seeds, results combined in point order).
RuntimeProbeFigures measureRuntimeProbes(const HarmonicBakeFile& bake, const BakeGridTable& table, const Cage& cage);

// runtime_interface_continuity, runtime_partition_of_unity, runtime_linear_precision,
// runtime_raw_partition_of_unity, runtime_raw_linear_precision, runtime_min_weight.
std::vector<BakeCheck> runtimeProbeChecks(const RuntimeProbeFigures& f, const BakeThresholds& t);

nlohmann::json runtimeProbeJson(const RuntimeProbeFigures& f);
nlohmann::json levelFiguresJson(const SampleFigures& s, const BakeGridTable& table);
nlohmann::json interfaceJson(const InterfaceFigures& f, const BakeGridTable& table);

}  // namespace cagebake::cli
