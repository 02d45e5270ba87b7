// Runtime checks of a version-2 bake for `cagebake verify` (verify_levels.h).
#include "verify_levels.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "cagebake/grids/triangle_geometry.h"
#include "cagebake/runtime/bake_levels.h"
#include "cagebake/runtime/binder.h"

namespace cagebake::cli {
namespace {

constexpr std::size_t kInterfaceProbes = 2048;  // pairs across interface faces
constexpr std::size_t kUniformProbes = 2048;    // random points inside the cage
constexpr double kSideOffset = 1e-7;            // fine voxels either side of a face: the gradient
                                                // term (|dw/du| <= 1 per voxel) stays below 2e-7

double distanceToCage(const Cage& cage, const Vec3& x) {
  double best = std::numeric_limits<double>::infinity();
  Vec3 bary;
  for (const Triangle& t : cage.triangles)
    best = std::min(best, norm(x - closestPointOnTriangle(x, cage.vertices[t[0]], cage.vertices[t[1]], cage.vertices[t[2]], bary)));
  return best;
}

// Uniform points of the cage's box that lie inside the cage (mt19937, fixed seed).
std::vector<Vec3> uniformInside(const Cage& cage, std::size_t count) {
  std::mt19937 random(20261218u);
  const auto unit = [&random] { return (double(random()) + 0.5) / 4294967296.0; };
  std::vector<Vec3> out;
  const Vec3 lo = cage.boundsMin, size = cage.boundsMax - cage.boundsMin;
  for (std::size_t attempt = 0; attempt < 32 * count && out.size() < count; ++attempt) {
    const Vec3 x{lo.x + size.x * unit(), lo.y + size.y * unit(), lo.z + size.z * unit()};
    if (insideCage(cage, x)) out.push_back(x);
  }
  return out;
}

}  // namespace

RuntimeProbeFigures measureRuntimeProbes(const HarmonicBakeFile& bake, const BakeGridTable& table, const Cage& cage) {
  RuntimeProbeFigures f;
  const BakeSamples& samples = bake.samples();
  const std::size_t V = table.vertexCount;
  const double h = table.layout().voxelSize;
  const std::vector<InterfaceProbe> probes = interfaceProbes(table, kInterfaceProbes);

  // 1. Continuity: the runtime's weights either side of each face.
  struct Pair {
    double jump = 0.0;
    int levels[2] = {0, 0};
  };
  std::vector<Pair> pairs(probes.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, probes.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<double> a(V), b(V);
    for (std::size_t p = r.begin(); p < r.end(); ++p) {
      const Vec3 offset = (kSideOffset * h) * probes[p].normal;
      std::fill(a.begin(), a.end(), 0.0);
      std::fill(b.begin(), b.end(), 0.0);
      addBakeWeights(samples, probes[p].point - offset, 1.0, a.data(), &pairs[p].levels[0]);
      addBakeWeights(samples, probes[p].point + offset, 1.0, b.data(), &pairs[p].levels[1]);
      for (std::size_t i = 0; i < V; ++i) pairs[p].jump = std::max(pairs[p].jump, std::abs(a[i] - b[i]));
    }
  });
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    ++f.pairs;
    if (pairs[p].levels[0] != pairs[p].levels[1]) ++f.pairsAcrossLevels;
    if (!(pairs[p].jump <= f.maxJump)) {
      f.maxJump = pairs[p].jump, f.worstPoint = probes[p].point;
      f.worstLevels[0] = pairs[p].levels[0], f.worstLevels[1] = pairs[p].levels[1];
    }
  }

  // 2. Points within a fine voxel of the interfaces, then uniform ones; bound as bind does.
  std::mt19937 random(15u);
  const auto signedUnit = [&random] { return 2.0 * ((double(random()) + 0.5) / 4294967296.0) - 1.0; };
  for (const InterfaceProbe& p : probes) f.points.push_back(p.point + h * Vec3{signedUnit(), signedUnit(), signedUnit()});
  for (const Vec3& x : uniformInside(cage, kUniformProbes)) f.points.push_back(x);
  HarmonicBindOptions options;
  options.threshold = 0.0;
  options.outside = OutsidePolicy::Defer;
  options.pointsName = "the runtime probes";
  const HarmonicBinding bound = bindHarmonicPoints(bake, f.points, options);
  f.bound = measureModel(table, cage, "runtime probes", f.points, BoundRows{&bound.weights, &bound.flags});

  // 3. The raw runtime weights more than a fine voxel inside.
  const Vec3 centre = 0.5 * (cage.boundsMin + cage.boundsMax);
  std::vector<double> unity(f.points.size(), -1.0), linear(f.points.size(), 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, f.points.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<double> w(V);
    for (std::size_t p = r.begin(); p < r.end(); ++p) {
      const Vec3& x = f.points[p];
      if ((bound.flags[p] & kPointExtended) || distanceToCage(cage, x) <= h) continue;
      std::fill(w.begin(), w.end(), 0.0);
      if (!(addBakeWeights(samples, x, 1.0, w.data()) > 0.0)) continue;
      double sum = 0.0;
      Vec3 s;
      for (std::size_t i = 0; i < V; ++i) sum += w[i], s += w[i] * (cage.vertices[i] - centre);
      unity[p] = std::abs(sum - 1.0);
      linear[p] = norm(s - (x - centre)) / cage.diagonal;
    }
  });
  for (std::size_t p = 0; p < f.points.size(); ++p) {
    if (unity[p] < 0.0) continue;
    ++f.deepPoints;
    f.rawMaxUnityError = std::max(f.rawMaxUnityError, unity[p]);
    if (!(linear[p] <= f.rawMaxLinearError)) f.rawMaxLinearError = linear[p], f.rawWorstPoint = p;
  }
  return f;
}

std::vector<BakeCheck> runtimeProbeChecks(const RuntimeProbeFigures& f, const BakeThresholds& t) {
  const auto at = [&f](std::size_t p) {
    const Vec3& x = f.points[p];
    return "at probe point " + std::to_string(p) + " (" + scientific(x.x) + ", " + scientific(x.y) + ", " + scientific(x.z) + ")";
  };
  std::vector<BakeCheck> c;
  const Vec3& w = f.worstPoint;
  c.push_back(makeBakeCheck("runtime_interface_continuity", "runtime interface continuity",
                            "max |w_i(x + e n) - w_i(x - e n)| across level interfaces", f.maxJump, t.maxInterfaceJump,
                            f.pairs ? "at (" + scientific(w.x) + ", " + scientific(w.y) + ", " + scientific(w.z) + "), levels " +
                                          std::to_string(f.worstLevels[0]) + " / " + std::to_string(f.worstLevels[1])
                                    : std::string()));
  c.push_back(makeBakeCheck("runtime_partition_of_unity", "runtime partition of unity", "max |sum w - 1| of bind's weights",
                            f.bound.maxUnityError, t.maxUnityError));
  c.push_back(makeBakeCheck("runtime_linear_precision", "runtime linear precision",
                            "max |sum w v - x| / diagonal of bind's weights", f.bound.maxLinearError, t.maxLinearError,
                            f.points.empty() ? std::string() : at(f.bound.worstLinearPoint)));
  c.push_back(makeBakeCheck("runtime_raw_partition_of_unity", "runtime raw partition of unity",
                            "max |sum w - 1| of the trilinear samples more than a voxel inside", f.rawMaxUnityError,
                            t.maxUnityError));
  c.push_back(makeBakeCheck("runtime_raw_linear_precision", "runtime raw linear precision",
                            "max |sum w v - x| / diagonal of the trilinear samples more than a voxel inside",
                            f.rawMaxLinearError, t.maxLinearError, f.deepPoints ? at(f.rawWorstPoint) : std::string()));
  c.push_back(makeBakeCheck("runtime_min_weight", "runtime min weight", "min w_i of bind's weights", f.bound.minWeight,
                            t.minWeight, f.points.empty() ? std::string() : at(f.bound.minWeightPoint), true));
  return c;
}

nlohmann::json runtimeProbeJson(const RuntimeProbeFigures& f) {
  return {{"interface_pairs", f.pairs},
          {"interface_pairs_across_levels", f.pairsAcrossLevels},
          {"max_interface_jump", f.maxJump},
          {"worst_interface_point", {f.worstPoint.x, f.worstPoint.y, f.worstPoint.z}},
          {"worst_interface_levels", {f.worstLevels[0], f.worstLevels[1]}},
          {"points", f.points.size()},
          {"points_outside", f.bound.outside},
          {"points_without_data", f.bound.withoutData},
          {"max_unity_error", f.bound.maxUnityError},
          {"max_linear_error_relative", f.bound.maxLinearError},
          {"min_weight", f.bound.minWeight},
          {"deep_points", f.deepPoints},
          {"raw_max_unity_error", f.rawMaxUnityError},
          {"raw_max_linear_error_relative", f.rawMaxLinearError}};
}

nlohmann::json levelFiguresJson(const SampleFigures& s, const BakeGridTable& table) {
  nlohmann::json out = nlohmann::json::array();
  for (const LevelSampleFigures& l : s.levels)
    out.push_back({{"level", l.level},
                   {"voxel_size", std::ldexp(table.layout().voxelSize, l.level)},
                   {"stored_samples", l.storedSamples},
                   {"interior_samples", l.interiorSamples},
                   {"leaf_cells", l.level == 0 ? (table.metadata.levelLeaves.empty() ? nlohmann::json(nullptr)
                                                                                     : nlohmann::json(table.metadata.levelLeaves[0]))
                                               : nlohmann::json(table.coarse[std::size_t(l.level - 1)].leafKeys.size())},
                   {"max_unity_error", l.maxUnityError},
                   {"min_weight", l.minWeight},
                   {"max_weight", l.maxWeight},
                   {"max_linear_error_relative", l.maxLinearError}});
  return out;
}

nlohmann::json interfaceJson(const InterfaceFigures& f, const BakeGridTable& table) {
  nlohmann::json worst = nullptr;
  if (f.worstSample >= 0) {
    const auto c = table.coordinates(f.worstSample);
    worst = {c[0], c[1], c[2]};
  }
  return {{"compared_nodes", f.comparedNodes}, {"coincident_nodes", f.coincidentNodes}, {"hanging_nodes", f.hangingNodes},
          {"max_jump", f.maxJump},           {"worst_sample", worst},                 {"worst_level", f.worstLevel},
          {"worst_coarse_level", f.worstCoarseLevel}, {"worst_vertex", f.worstVertex}};
}

}  // namespace cagebake::cli
