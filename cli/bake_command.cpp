// cagebake bake CAGE -o BAKE.vdb [--resolution N] [--tolerance T] ...
#include <sys/resource.h>
#include <sys/stat.h>

#include <cmath>
#include <memory>

#include "cagebake/bake/cage_sdf.h"
#include "cagebake/bake/harmonic_bake.h"
#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cli_support.h"

namespace cagebake::cli {
namespace {

struct BakeOptions {
  CommonOptions common;
  std::string cage, output, maxMemory;
  int resolution = 128;
  double tolerance = 1e-6;
  int maxIterations = 200;
  double prune = 1e-9;
  bool allowInexact = false;
};

double peakRssBytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) * 1024.0;  // Linux reports KiB
}

// The output grids: a float per valued sample per vertex, VDB leaves partly filled (x 1.6),
// plus the signed distance grid; valued samples from the cage's volume and area.
double estimateGridBytes(const Cage& cage, const BakeDomain& domain) {
  double volume = 0.0, area = 0.0;
  for (const auto& t : cage.triangles)
    volume += dot(cage.vertices[t[0]], cross(cage.vertices[t[1]], cage.vertices[t[2]]));
  for (double a : cage.areas) area += a;
  const double h = domain.voxelSize;
  const double valued = std::fabs(volume) / 6.0 / (h * h * h) + 4.0 * area / (h * h);
  return valued * 4.0 * 1.6 * double(cage.vertexCount() + 1);
}

nlohmann::json solverJson(const HarmonicBake& bake, double sdfSeconds) {
  const auto& s = bake.stats;
  nlohmann::json blocks = nlohmann::json::array();
  for (const BakeBlock& b : bake.blocks)
    blocks.push_back({{"first_vertex", b.firstVertex}, {"lanes", b.lanes}, {"iterations", b.iterations}});
  nlohmann::json residuals = nlohmann::json::array(), iterations = nlohmann::json::array();
  for (const auto& r : bake.vertexReports) {
    residuals.push_back(r.residual);
    iterations.push_back(r.iterations);
  }
  return {{"voxels",
           {{"samples", s.samples},
            {"inside", s.insideSamples},
            {"unknowns", s.unknowns},
            {"dirichlet", s.dirichletSamples},
            {"band", s.bandSamples},
            {"band_unresolved", s.unresolvedBand}}},
          {"crossings", s.crossings},
          {"cuts", s.cuts},
          {"repaired_segments", s.repairedSegments},
          {"levels", s.levels},
          {"blocks", blocks},
          {"iterations_max", s.maxIterations},
          {"iterations_per_vertex", iterations},
          {"residual_max", s.maxResidual},
          {"residual_per_vertex", residuals},
          {"max_unity_error", s.maxUnityError},
          {"max_linear_error", s.maxLinearError},
          {"seconds",
           {{"voxelize", s.secondsVoxelize},
            {"system", s.secondsSystem},
            {"solve", s.secondsSolve},
            {"band", s.secondsBand},
            {"sdf", sdfSeconds}}}};
}

int runBake(const BakeOptions& o) {
  const auto threads = limitThreads(o.common);
  Stopwatch clock;
  if (!hasExtension(o.output, "vdb"))
    throw Error(ExitCode::Usage, o.output, "a bake is written as OpenVDB: the output must end in .vdb");
  if (!(o.tolerance > 0.0 && o.tolerance < 1.0))
    throw Error(ExitCode::Usage, "--tolerance", "must be in (0, 1), got " + std::to_string(o.tolerance));
  if (o.resolution < kMinResolution || o.resolution > kMaxResolution)
    throw Error(ExitCode::Usage, "--resolution",
                "must be in [" + std::to_string(kMinResolution) + ", " + std::to_string(kMaxResolution) + "], got " +
                    std::to_string(o.resolution));
  if (o.maxIterations < 1) throw Error(ExitCode::Usage, "--max-iterations", "must be >= 1");
  if (!(o.prune >= 0.0 && o.prune < 1e-3)) throw Error(ExitCode::Usage, "--prune", "must be in [0, 1e-3)");
  const std::uint64_t memoryLimit = o.maxMemory.empty() ? defaultMemoryLimit() : parseBytes(o.maxMemory, "--max-memory");
  checkOutputWritable(o.output, {o.cage});

  const Cage cage = loadCage(o.cage);
  for (const std::string& w : cageWarnings(cage)) warn(o.common, o.cage, w);

  HarmonicBakeOptions options;
  options.resolution = o.resolution;
  options.tolerance = o.tolerance;
  options.maxIterations = o.maxIterations;
  const BakeDomain domain = makeBakeDomain(cage, options.resolution, options.margin);
  const double estimate = double(estimateHarmonicBakeBytes(cage, domain, options)) + estimateGridBytes(cage, domain);
  if (estimate > double(memoryLimit))
    throw Error(ExitCode::Resources, o.cage,
                "a bake at resolution " + std::to_string(o.resolution) + " (" + std::to_string(domain.dims[0]) + " x " +
                    std::to_string(domain.dims[1]) + " x " + std::to_string(domain.dims[2]) + " samples, " +
                    std::to_string(cage.vertexCount()) + " weight grids) needs about " + formatBytes(estimate) +
                    ", over the limit of " + formatBytes(double(memoryLimit)),
                "lower --resolution (memory grows with its cube) or raise --max-memory");

  BakeGridLayout layout;
  layout.resolution = domain.resolution;
  layout.margin = domain.margin;
  layout.voxelSize = domain.voxelSize;
  layout.origin = domain.origin;
  layout.dims = domain.dims;

  initializeOpenVdb();
  openvdb::GridPtrVec grids;
  grids.reserve(cage.vertexCount() + 1);
  HarmonicBake bake;
  {
    Progress progress(o.common, "bake: cage vertices solved", cage.vertexCount(), "iterations in the last block");
    options.progress = [&](int done, int, int iterations) {
      progress.counter()->store(std::size_t(done));
      progress.detail()->store(iterations);
    };
    bake = bakeHarmonic(cage, options, [&](int vertex, const double* values, const HarmonicBake& b) {
      for (std::size_t i = 0; i < b.valued.size(); ++i)
        if (!std::isfinite(values[i]))
          throw Error(ExitCode::Internal, o.cage,
                      "internal error: non-finite weight for cage vertex " + std::to_string(vertex) +
                          " (a bug: please report it with the cage)");
      grids.push_back(makeWeightGrid(layout, std::size_t(vertex), cage.vertexCount(), b.valued.samples.data(), values,
                                     b.valued.size(), o.prune));
    });
    progress.finish();
  }
  int worst = -1;
  for (std::size_t v = 0; v < bake.vertexReports.size(); ++v)
    if (!bake.vertexReports[v].converged && (worst < 0 || bake.vertexReports[v].residual > bake.vertexReports[std::size_t(worst)].residual))
      worst = int(v);
  if (worst >= 0) {
    const auto& r = bake.vertexReports[std::size_t(worst)];
    char buf[256];
    std::snprintf(buf, sizeof buf, "cage vertex %d did not converge: residual %.3g after %d iterations (target %.3g)", worst,
                  r.residual, r.iterations, options.tolerance * options.residualFactor);
    if (!o.allowInexact)
      throw Error(ExitCode::CheckFailed, o.cage, buf, "raise --max-iterations or --tolerance, or pass --allow-inexact");
    warn(o.common, o.cage, std::string(buf) + " (--allow-inexact: written anyway)");
  }

  Stopwatch sdfClock;
  SignFixes fixes;
  grids.push_back(makeCageSignedDistance(cage, layout, bake.valued, fixes));
  const double sdfSeconds = sdfClock.seconds();

  nlohmann::json solver = solverJson(bake, sdfSeconds);
  solver["sdf_sign_fixes"] = {{"made_inside", fixes.madeInside}, {"made_outside", fixes.madeOutside}};
  BakeMetadata meta;
  meta.toolVersion = CAGEBAKE_VERSION;
  meta.cageVertices = cage.vertices;
  meta.cageTriangles = cage.triangles;
  meta.cageFingerprint = cageFingerprint(cage);
  meta.layout = layout;
  meta.tolerance = options.tolerance;
  meta.residualTarget = options.tolerance * options.residualFactor;
  meta.tinyTheta = options.tinyTheta;
  meta.pruneTolerance = o.prune;
  meta.maxResidual = bake.stats.maxResidual;
  meta.maxIterations = bake.stats.maxIterations;
  meta.maxUnityError = bake.stats.maxUnityError;
  meta.maxLinearError = bake.stats.maxLinearError;
  meta.statsJson = solver.dump();
  Stopwatch writeClock;
  writeBakeFile(o.output, meta, grids);
  const double writeSeconds = writeClock.seconds();
  struct stat st {};
  const double fileBytes = ::stat(o.output.c_str(), &st) == 0 ? double(st.st_size) : 0.0;

  say(o.common, "baked " + std::to_string(cage.vertexCount()) + " harmonic coordinates on " +
                    std::to_string(bake.stats.unknowns) + " interior voxels (" + std::to_string(bake.stats.maxIterations) +
                    " iterations) in " + std::to_string(clock.seconds()) + " s -> " + o.output);
  solver["seconds"]["write"] = writeSeconds;
  printJson(o.common, {{"command", "bake"},
                       {"cage", o.cage},
                       {"output", o.output},
                       {"cage_vertices", cage.vertexCount()},
                       {"cage_triangles", cage.triangleCount()},
                       {"cage_fingerprint", meta.cageFingerprint},
                       {"resolution", o.resolution},
                       {"voxel_size", layout.voxelSize},
                       {"dims", {layout.dims[0], layout.dims[1], layout.dims[2]}},
                       {"tolerance", o.tolerance},
                       {"residual_target", meta.residualTarget},
                       {"prune_tolerance", o.prune},
                       {"solver", solver},
                       {"estimated_bytes", estimate},
                       {"peak_rss_bytes", peakRssBytes()},
                       {"file_bytes", fileBytes},
                       {"seconds_total", clock.seconds()}});
  return 0;
}

}  // namespace

void registerBake(CLI::App& app, int& exitCode) {
  auto options = std::make_shared<BakeOptions>();
  CLI::App* sub = app.add_subcommand("bake", "Harmonic coordinates of a cage on a sparse grid, written as one .vdb");
  sub->add_option("cage", options->cage, "Closed, outward-oriented cage mesh")->required();
  sub->add_option("-o,--output", options->output, "Bake file (.vdb)")->required();
  sub->add_option("--resolution", options->resolution, "Voxels along the cage's longest bounding-box side (default 128)");
  sub->add_option("--tolerance", options->tolerance,
                  "Accuracy asked of the weights; the solver stops each vertex at 1e-2 x this relative residual (default 1e-6)");
  sub->add_option("--max-iterations", options->maxIterations, "CG iteration cap per block of vertices (default 200)");
  sub->add_option("--prune", options->prune, "Weights with |w| below this are not stored (default 1e-9)");
  sub->add_option("--max-memory", options->maxMemory, "Refuse above this estimate (default: 75% of RAM), e.g. 2G");
  sub->add_flag("--allow-inexact", options->allowInexact, "Write the bake even if a vertex misses its tolerance");
  addCommonOptions(*sub, options->common);
  sub->callback([options, &exitCode] { exitCode = runBake(*options); });
}

}  // namespace cagebake::cli
