// Bake to .vdb (bake_writer.h).
#include "cagebake/bake/bake_writer.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/number_text.h"

namespace cagebake {
namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string jsonNumber(double x) {
  return formatDouble(x, 17);  // %.17g in the C locale, whatever the process's
}

}  // namespace

std::string solverStatsJson(const HarmonicBake& bake, const SignFixes& fixes) {
  // Written by hand (grids/ and bake/ do not depend on a JSON library); keys as in --json.
  const auto& s = bake.stats;
  std::string j = "{\"voxels\":{\"samples\":" + std::to_string(s.samples) + ",\"inside\":" + std::to_string(s.insideSamples) +
                  ",\"unknowns\":" + std::to_string(s.unknowns) + ",\"dirichlet\":" + std::to_string(s.dirichletSamples) +
                  ",\"band\":" + std::to_string(s.bandSamples) + ",\"band_wall\":" + std::to_string(s.wallBand) + ",\"band_thin_ghost\":" + std::to_string(s.thinGhostBand) + ",\"band_plane\":" + std::to_string(s.planeBand) + ",\"band_averaged\":" + std::to_string(s.averagedBand) + ",\"band_unresolved\":" + std::to_string(s.unresolvedBand) +
                  "},\"refined\":{\"unknowns\":" + std::to_string(s.refinedUnknowns) + ",\"samples\":" + std::to_string(s.refinedSamples) +
                  ",\"over_budget\":" + (s.refinementOverBudget ? "true" : "false") + "}" +
                  ",\"crossings\":" + std::to_string(s.crossings) + ",\"cuts\":" + std::to_string(s.cuts) +
                  ",\"repaired_segments\":" + std::to_string(s.repairedSegments) + ",\"levels\":" + std::to_string(s.levels) +
                  ",\"blocks\":[";
  for (std::size_t b = 0; b < bake.blocks.size(); ++b)
    j += std::string(b ? "," : "") + "{\"first_vertex\":" + std::to_string(bake.blocks[b].firstVertex) +
         ",\"lanes\":" + std::to_string(bake.blocks[b].lanes) + ",\"iterations\":" + std::to_string(bake.blocks[b].iterations) + "}";
  j += "],\"iterations_max\":" + std::to_string(s.maxIterations) + ",\"iterations_per_vertex\":[";
  for (std::size_t v = 0; v < bake.vertexReports.size(); ++v)
    j += std::string(v ? "," : "") + std::to_string(bake.vertexReports[v].iterations);
  j += "],\"residual_max\":" + jsonNumber(s.maxResidual) + ",\"residual_per_vertex\":[";
  for (std::size_t v = 0; v < bake.vertexReports.size(); ++v)
    j += std::string(v ? "," : "") + jsonNumber(bake.vertexReports[v].residual);
  j += "],\"max_unity_error\":" + jsonNumber(s.maxUnityError) + ",\"max_linear_error\":" + jsonNumber(s.maxLinearError) +
       ",\"sdf_sign_fixes\":{\"made_inside\":" + std::to_string(fixes.madeInside) +
       ",\"made_outside\":" + std::to_string(fixes.madeOutside) + "}}";
  return j;
}

BakeWriteResult writeHarmonicBake(const Cage& cage, const std::string& cagePath, const std::string& output,
                                  const BakeWriteOptions& options) {
  initializeOpenVdb();
  BakeWriteResult result;
  const BakeDomain domain = makeBakeDomain(cage, options.bake.resolution, options.bake.margin);
  if (!(domain.voxelSize >= kMinBakeVoxelSize)) {
    char size[96];
    std::snprintf(size, sizeof size, "the voxel size %s at resolution %d is below OpenVDB's smallest, %s",
                  formatDouble(domain.voxelSize, 3).c_str(), domain.resolution, formatDouble(kMinBakeVoxelSize, 3).c_str());
    throw Error(ExitCode::DataError, cagePath, std::string(size) + " world units (the cage is too small)",
                "scale the cage up (and the model with it) or lower --resolution");
  }
  BakeGridLayout& layout = result.metadata.layout;
  layout.resolution = domain.resolution;
  layout.margin = domain.margin;
  layout.voxelSize = domain.voxelSize;
  layout.origin = domain.origin;
  layout.dims = domain.dims;

  openvdb::GridPtrVec grids;
  grids.reserve(cage.vertexCount() + 1);
  result.bake = bakeHarmonic(cage, options.bake, [&](int vertex, const double* values, const HarmonicBake& b) {
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < b.valued.size(); ++i)
      if (!std::isfinite(values[i]))
        throw Error(ExitCode::Internal, cagePath,
                    "internal error: non-finite weight for cage vertex " + std::to_string(vertex) +
                        " (a bug: please report it with the cage)");
    grids.push_back(makeWeightGrid(layout, std::size_t(vertex), cage.vertexCount(), b.valued.samples.data(), values,
                                   b.valued.size(), options.pruneTolerance));
    result.secondsGrids += secondsSince(start);
  });
  const HarmonicBake& bake = result.bake;
  // A cage thinner than a voxel everywhere leaves no sample inside it: such a bake could never
  // be bound (bind and verify refuse it), so it is not written.
  if (bake.stats.unknowns == 0 && bake.stats.dirichletSamples == 0) {
    const std::string size = formatDouble(domain.voxelSize, 3);
    throw Error(ExitCode::DataError, cagePath,
                "no grid sample lies inside the cage at resolution " + std::to_string(domain.resolution) +
                    " (it is thinner than a voxel, " + size + " world units, everywhere)",
                "raise --resolution");
  }
  const double target = options.bake.tolerance * options.bake.residualFactor;

  int worst = -1;
  for (std::size_t v = 0; v < bake.vertexReports.size(); ++v)
    if (!bake.vertexReports[v].converged &&
        (worst < 0 || bake.vertexReports[v].residual > bake.vertexReports[std::size_t(worst)].residual))
      worst = int(v);
  if (worst >= 0) {
    const auto& r = bake.vertexReports[std::size_t(worst)];
    char buf[256];
    std::snprintf(buf, sizeof buf, "cage vertex %d did not converge: residual %s after %d iterations (target %s)",
                  worst, formatDouble(r.residual, 3).c_str(), r.iterations, formatDouble(target, 3).c_str());
    if (!options.allowInexact)
      throw Error(ExitCode::CheckFailed, cagePath, buf, "raise --max-iterations or --tolerance, or pass --allow-inexact");
    result.inexactMessage = buf;
  }
  // The stopping rule bounds residuals, not errors (docs/harmonic.md "Stopping"): check what the
  // file promises at every interior sample of the double solution, |sum w - 1| <= tolerance and
  // |sum w v - x| <= 10 tolerance x diagonal (1e-6 and 1e-5 x diagonal by default), before it
  // is written. The shipped cages at 128 reach |sum w - 1| = 3.5e-9 (WireSphere) to 3.1e-8
  // (Ogre), so this only catches a defect or an ill-conditioned cage the residual target misses.
  const double unityAllowed = options.bake.tolerance, linearAllowed = 10.0 * options.bake.tolerance;
  const double linearRelative = cage.diagonal > 0.0 ? bake.stats.maxLinearError / cage.diagonal : 0.0;
  if (!(bake.stats.maxUnityError <= unityAllowed && linearRelative <= linearAllowed)) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "the weights miss their accuracy check: max |sum w - 1| = %s (allowed %s), max |sum w v - x| = %s x "
                  "diagonal (allowed %s)",
                  formatDouble(bake.stats.maxUnityError, 3).c_str(), formatDouble(unityAllowed, 3).c_str(),
                  formatDouble(linearRelative, 3).c_str(), formatDouble(linearAllowed, 3).c_str());
    if (!options.allowInexact)
      throw Error(ExitCode::CheckFailed, cagePath, buf, "lower --tolerance (e.g. 1e-7), or pass --allow-inexact");
    result.inexactMessage += (result.inexactMessage.empty() ? "" : "; ") + std::string(buf);
  }

  auto t0 = std::chrono::steady_clock::now();
  auto sdf = makeCageSignedDistance(cage, layout, bake.valued, result.signFixes);
  setGridChecksum(*sdf);
  grids.push_back(sdf);
  result.secondsSdf = secondsSince(t0);

  BakeMetadata& meta = result.metadata;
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
  meta.statsJson = solverStatsJson(bake, result.signFixes);
  t0 = std::chrono::steady_clock::now();
  writeBakeFile(output, meta, grids);
  result.secondsWrite = secondsSince(t0);
  return result;
}

}  // namespace cagebake
