// Bake to .vdb (bake_writer.h).
#include "cagebake/bake/bake_writer.h"

#include <chrono>
#include <cmath>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cagebake/bake/control_handles.h"
#include "cagebake/bake/partial_bake.h"
#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/error.h"
#include "cagebake/runtime/harmonic_bake_file_vdb.h"

namespace cagebake {
namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::string solverStatsJson(const HarmonicBake& bake, const SignFixes& fixes) {
  // Keys in this order (as --json prints them). nlohmann writes integers exactly and doubles
  // in the shortest form that reads back to the same double, independent of the locale.
  const auto& s = bake.stats;
  nlohmann::ordered_json j;
  j["voxels"] = {{"samples", s.samples},
                 {"inside", s.insideSamples},
                 {"unknowns", s.unknowns},
                 {"dirichlet", s.dirichletSamples},
                 {"band", s.bandSamples},
                 {"band_wall", s.wallBand},
                 {"band_thin_ghost", s.thinGhostBand},
                 {"band_plane", s.planeBand},
                 {"band_averaged", s.averagedBand},
                 {"band_unresolved", s.unresolvedBand}};
  j["refined"] = {{"unknowns", s.refinedUnknowns}, {"samples", s.refinedSamples}, {"over_budget", s.refinementOverBudget}};
  j["crossings"] = s.crossings;
  j["cuts"] = s.cuts;
  j["repaired_segments"] = s.repairedSegments;
  j["levels"] = s.levels;
  nlohmann::ordered_json blocks = nlohmann::ordered_json::array();
  for (const auto& b : bake.blocks)
    blocks.push_back({{"first_vertex", b.firstVertex}, {"lanes", b.lanes}, {"iterations", b.iterations}});
  j["blocks"] = std::move(blocks);
  j["iterations_max"] = s.maxIterations;
  nlohmann::ordered_json iterations = nlohmann::ordered_json::array(), residuals = nlohmann::ordered_json::array();
  for (const auto& v : bake.vertexReports) {
    iterations.push_back(v.iterations);
    residuals.push_back(v.residual);
  }
  j["iterations_per_vertex"] = std::move(iterations);
  j["residual_max"] = s.maxResidual;
  j["residual_per_vertex"] = std::move(residuals);
  j["max_unity_error"] = s.maxUnityError;
  j["max_linear_error"] = s.maxLinearError;
  j["sdf_sign_fixes"] = {{"made_inside", fixes.madeInside}, {"made_outside", fixes.madeOutside}};
  return j.dump();
}

void checkBakeSolution(const Cage& cage, const std::string& cagePath, const BakeWriteOptions& options, BakeWriteResult& w) {
  const HarmonicBake& bake = w.bake;
  const double target = options.bake.tolerance * options.bake.residualFactor;
  // A partial bake (options.partial) checks its own vertices; the accuracy check needs every
  // vertex's weights, so only the merge makes it.
  const std::size_t vFirst = options.partial ? std::size_t(options.bake.firstVertex) : 0;
  const std::size_t vEnd = options.partial && options.bake.lastVertex >= 0 ? std::size_t(options.bake.lastVertex) + 1
                                                                            : bake.vertexReports.size();
  int worst = -1;
  for (std::size_t v = vFirst; v < vEnd; ++v)
    if (!bake.vertexReports[v].converged &&
        (worst < 0 || bake.vertexReports[v].residual > bake.vertexReports[std::size_t(worst)].residual))
      worst = int(v);
  if (worst >= 0) {
    const auto& r = bake.vertexReports[std::size_t(worst)];
    const std::string message = fmt::format("cage vertex {} did not converge: residual {:.3g} after {} iterations "
                                            "(target {:.3g})",
                                            worst, r.residual, r.iterations, target);
    if (!options.allowInexact)
      throw Error(ExitCode::CheckFailed, cagePath, message, "allow more iterations or a larger tolerance, or write it inexact",
                  {"max-iterations", "tolerance", "allow-inexact"});
    w.inexactMessage = message;
  }
  // The stopping rule bounds residuals, not errors (docs/harmonic.md "Stopping"): check what the
  // file promises at every interior sample of the double solution, |sum w - 1| <= tolerance and
  // |sum w v - x| <= 10 tolerance x diagonal (1e-6 and 1e-5 x diagonal by default), before it
  // is written. The shipped cages at 128 reach |sum w - 1| = 3.5e-9 (WireSphere) to 3.1e-8
  // (Ogre), so this only catches a defect or an ill-conditioned cage the residual target misses.
  const double unityAllowed = options.bake.tolerance, linearAllowed = 10.0 * options.bake.tolerance;
  const double linearRelative = cage.diagonal > 0.0 ? bake.stats.maxLinearError / cage.diagonal : 0.0;
  if (!options.partial && !(bake.stats.maxUnityError <= unityAllowed && linearRelative <= linearAllowed)) {
    const std::string message = fmt::format("the weights miss their accuracy check: max |sum w - 1| = {:.3g} (allowed "
                                            "{:.3g}), max |sum w v - x| = {:.3g} x diagonal (allowed {:.3g})",
                                            bake.stats.maxUnityError, unityAllowed, linearRelative, linearAllowed);
    if (!options.allowInexact)
      throw Error(ExitCode::CheckFailed, cagePath, message, "lower the tolerance (e.g. 1e-7), or write it inexact",
                  {"tolerance", "allow-inexact"});
    w.inexactMessage += (w.inexactMessage.empty() ? "" : "; ") + message;
  }
}

void fillBakeMetadata(const Cage& cage, const BakeWriteOptions& options, BakeWriteResult& w) {
  const HarmonicBake& bake = w.bake;
  const double target = options.bake.tolerance * options.bake.residualFactor;
  BakeMetadata& meta = w.metadata;
  meta.toolVersion = options.toolVersion;
  meta.cageVertices = cage.vertices;
  meta.cageTriangles = cage.triangles;
  meta.cageFingerprint = cageFingerprint(cage);
  meta.tolerance = options.bake.tolerance;
  meta.residualTarget = target;
  meta.tinyTheta = options.bake.tinyTheta;
  meta.pruneTolerance = options.pruneTolerance;
  meta.maxResidual = bake.stats.maxResidual;
  meta.maxIterations = bake.stats.maxIterations;
  meta.maxUnityError = bake.stats.maxUnityError;
  meta.maxLinearError = bake.stats.maxLinearError;
  meta.statsJson = solverStatsJson(bake, w.signFixes);
  if (options.bake.handles)
    meta.handlesJson = encodeControlHandles(*options.bake.handles, bake.stats.handleMinValue);  // docs/handles.md
}

BakeWriteResult writeHarmonicBake(const Cage& cage, const std::string& cagePath, const std::string& output,
                                  const BakeWriteOptions& options) {
  initializeOpenVdb();
  BakeWriteResult result;
  const BakeDomain domain = makeBakeDomain(cage, options.bake.resolution, options.bake.margin);
  if (!(domain.voxelSize >= kMinBakeVoxelSize)) {
    throw Error(ExitCode::DataError, cagePath,
                fmt::format("the voxel size {:.3g} at resolution {} is below OpenVDB's smallest, {:.3g} world units (the "
                            "cage is too small)",
                            domain.voxelSize, domain.resolution, kMinBakeVoxelSize),
                "scale the cage up (and the model with it) or lower the resolution", {"resolution"});
  }
  BakeGridLayout& layout = result.metadata.layout;
  layout = domain;  // its BakeGridLayout part (bake_domain.h)

  openvdb::GridPtrVec grids;
  grids.reserve(cage.vertexCount() + 1);
  HarmonicBakeOptions bakeOptions = options.bake;
  PartialCheckSums partChecks;  // a partial bake's block sums (partial_bake.h)
  if (options.partial)
    bakeOptions.blockSums = [&](const BakeBlock& block, const double* unity, const double* linear, const HarmonicBake& b) {
      partChecks.add(block, unity, linear, b);
    };
  const int vFirst = options.partial ? options.bake.firstVertex : 0;
  const int vLast = options.partial && options.bake.lastVertex >= 0 ? options.bake.lastVertex : int(cage.vertexCount()) - 1;
  result.bake = bakeHarmonic(cage, bakeOptions, [&](int vertex, const double* values, const HarmonicBake& b) {
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < b.valued.size(); ++i)
      if (!std::isfinite(values[i]))
        throw Error(ExitCode::Internal, cagePath,
                    fmt::format("internal error: non-finite weight for cage vertex {} (a bug: please report it with "
                                "the cage)",
                                vertex));
    grids.push_back(makeWeightGrid(layout, std::size_t(vertex), cage.vertexCount(), b.valued.samples.data(), values,
                                   b.valued.size(), options.pruneTolerance));
    result.secondsGrids += secondsSince(start);
  });
  const HarmonicBake& bake = result.bake;
  // A cage thinner than a voxel everywhere leaves no sample inside it: such a bake could never
  // be bound (bind and verify refuse it), so it is not written.
  if (bake.stats.unknowns == 0 && bake.stats.dirichletSamples == 0) {
    throw Error(ExitCode::DataError, cagePath,
                fmt::format("no grid sample lies inside the cage at resolution {} (it is thinner than a voxel, {:.3g} "
                            "world units, everywhere)",
                            domain.resolution, domain.voxelSize),
                "raise the resolution", {"resolution"});
  }
  checkBakeSolution(cage, cagePath, options, result);

  auto t0 = std::chrono::steady_clock::now();
  if (!options.partial || vFirst == 0) {  // a partial bake: the part with vertex 0 carries it
    auto sdf = makeCageSignedDistance(cage, layout, bake.valued, result.signFixes);
    setGridChecksum(*sdf);
    grids.push_back(sdf);
  }
  result.secondsSdf = secondsSince(t0);

  fillBakeMetadata(cage, options, result);
  BakeMetadata& meta = result.metadata;
  if (options.partial) fillPartialMetadata(meta, bake, result.signFixes, {vFirst, vLast}, options.partBake, partChecks);
  t0 = std::chrono::steady_clock::now();
  if (options.writeTable && !options.partial) {  // a part's table would be partial: the merge writes it
    meta.tableVersion = kBakeTableVersion;
    writeBakeFile(output, meta, grids, [&](std::ostream& os, const std::string&) {
      const auto tt = std::chrono::steady_clock::now();
      writeBakeTable(os, meta, grids);
      result.secondsTrailer = secondsSince(tt);
    });
  } else if (options.writeTable) {  // a part: its table slice, so that merge copies its grids (docs/farm.md)
    meta.partTableVersion = kBakePartTableVersion;
    writeBakeFile(output, meta, grids,
                  [&](std::ostream& os, const std::string& written) {
      const auto tt = std::chrono::steady_clock::now();
      writeBakePartTable(os, written, meta, grids);
      result.secondsTrailer = secondsSince(tt);
    });
  } else {
    writeBakeFile(output, meta, grids);
  }
  result.secondsWrite = secondsSince(t0);
  return result;
}

}  // namespace cagebake
