// cagebake bake CAGE -o BAKE.vdb [--resolution N] [--tolerance T] ...
#include <sys/resource.h>
#include <sys/stat.h>

#include <cmath>
#include <memory>
#include <string>

#include "cagebake/bake/adaptive_bake.h"
#include "cagebake/bake/bake_pipeline.h"
#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "adaptive_options.h"
#include "cli_support.h"

namespace cagebake::cli {
namespace {

struct BakeOptions : SolveOptions {
  CommonOptions common;
  std::string cage, output, maxMemory;
  AdaptiveCliOptions adaptive;  // --levels (1: the uniform bake; default adaptive) and the layout (adaptive_options.h)
  std::string vertices;  // a partial bake (docs/farm.md)
  std::string controls;  // interior control handles (docs/handles.md)
};

double peakRssBytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) * 1024.0;  // Linux reports KiB
}

int runBake(const BakeOptions& o) {
  const auto threads = limitThreads(o.common);
  Stopwatch clock;
  // The pipeline is the library's (bake_pipeline.h), as the Python module's cagebake.bake:
  // the same options give the same bytes.
  HarmonicFileOptions options = harmonicFileOptionsOf(o);
  options.toolVersion = CAGEBAKE_VERSION;
  checkHarmonicFileOptions(o.output, options);
  const AdaptiveBakeOptions adaptive = adaptiveBakeOptionsOf(o.adaptive, o.noEdgeRefinement);
  options.vertices = o.vertices;
  options.controls = o.controls;
  options.maxMemoryBytes = o.maxMemory.empty() ? defaultMemoryLimit() : parseBytes(o.maxMemory, "--max-memory");
  checkOutputWritable(o.output, {o.cage});

  const Cage cage = loadCageAndWarn(o.common, o.cage);
  for (const std::string& w : cageWarnings(cage)) warn(o.common, o.cage, w);
  options.note = [&](const std::string& line) { say(o.common, line); };
  HarmonicFileResult baked;
  {
    Progress progress(o.common, "bake: cage vertices solved", cage.vertexCount(), "iterations in the last block");
    options.progress = [&](int done, int, int iterations) {
      progress.counter()->store(std::size_t(done));
      progress.detail()->store(iterations);
    };
    baked = adaptive.levels > 1 ? bakeAdaptiveFile(cage, o.cage, o.output, options, adaptive)
                         : bakeHarmonicFile(cage, o.cage, o.output, options);
    progress.finish();
  }
  for (const std::string& w : baked.warnings) warn(o.common, o.cage, w);
  const BakeWriteResult& result = baked.write;
  const int lanes = baked.blockLanes;
  const std::string& edgeRefinement = baked.edgeRefinement;
  const double estimate = baked.estimatedBytes;
  const HarmonicBake& bake = result.bake;
  const BakeGridLayout& layout = result.metadata.layout;
  struct stat st {};
  const double fileBytes = ::stat(o.output.c_str(), &st) == 0 ? double(st.st_size) : 0.0;
  nlohmann::json solver = nlohmann::json::parse(result.metadata.statsJson);
  solver["seconds"] = {{"voxelize", bake.stats.secondsVoxelize}, {"system", bake.stats.secondsSystem},
                       {"buffers", bake.stats.secondsBuffers}, {"solve", bake.stats.secondsSolve},       {"band", bake.stats.secondsBand}, {"refine", bake.stats.secondsRefine},
                       {"grids", result.secondsGrids},
                       {"sdf", result.secondsSdf},               {"write", result.secondsWrite}, {"table", result.secondsTrailer}};
  for (const auto& [phase, seconds] : baked.phaseSeconds) solver["seconds"][phase] = seconds;
  const BakeMetadata& meta = result.metadata;

  const std::size_t controls = result.metadata.cageVertices.size();  // cage + handle vertices
  say(o.common, "baked " + std::to_string(controls) + " harmonic coordinates" +
                    (controls > cage.vertexCount() ? " (" + std::to_string(controls - cage.vertexCount()) + " of handle vertices)" : "") + " on " +
                    std::to_string(bake.stats.unknowns) + " interior voxels (" + std::to_string(bake.stats.maxIterations) +
                    " iterations) in " + std::to_string(clock.seconds()) + " s -> " + o.output);
  printJson(o.common, {{"command", "bake"},
                       {"cage", o.cage},
                       {"output", o.output},
                       {"cage_vertices", cage.vertexCount()},
                       {"cage_triangles", cage.triangleCount()},
                       {"cage_fingerprint", meta.cageFingerprint},
                       {"handle_vertices", meta.cageVertices.size() - cage.vertexCount()},
                       {"resolution", o.resolution},
                       {"voxel_size", layout.voxelSize},
                       {"dims", {layout.dims[0], layout.dims[1], layout.dims[2]}},
                       {"tolerance", o.tolerance},
                       {"residual_target", meta.residualTarget},
                       {"prune_tolerance", o.prune},
                       {"solver", solver},
                       {"block_lanes", lanes},
                       {"edge_refinement", edgeRefinement},
                       {"estimated_bytes", estimate},
                       {"peak_rss_bytes", peakRssBytes()},
                       {"file_bytes", fileBytes},
                       {"seconds_total", clock.seconds()},
                       {"partial", meta.partial},
                       {"part_vertices", {meta.partFirst, meta.partLast}}});
  return 0;
}

}  // namespace

void registerBake(CLI::App& app, int& exitCode) {
  auto options = std::make_shared<BakeOptions>();
  CLI::App* sub = app.add_subcommand("bake", "Harmonic coordinates of a cage on a sparse grid, written as one .vdb");
  sub->add_option("cage", options->cage, "Closed, outward-oriented cage mesh")->required();
  sub->add_option("-o,--output", options->output, "Bake file (.vdb)")->required();
  sub->add_option("--resolution", options->resolution, "Voxels along the cage's longest bounding-box side, at the finest level (default " +
                      std::to_string(kDefaultResolution) + ")");
  sub->add_option("--tolerance", options->tolerance,
                  "Accuracy asked of the weights; the solver stops each vertex at 1e-3 x this relative residual (default 1e-6)");
  sub->add_option("--max-iterations", options->maxIterations, "CG iteration cap per block of vertices (default 200)");
  sub->add_option("--prune", options->prune, "Weights with |w| below this are not stored (default 1e-9)");
  sub->add_option("--max-memory", options->maxMemory, "Refuse above this estimate (default: 75% of RAM), e.g. 2G");
  sub->add_flag("--no-edge-refinement", options->noEdgeRefinement,
                "Solve on the plain grid only, without the 2x patch around re-entrant edges (faster, less accurate near them)");
  sub->add_option("--edge-dihedral", options->reentrant.minDihedralDegrees,
                  "Refine around edges whose interior dihedral exceeds this, degrees (default " +
                      std::to_string(int(ReentrantPatchOptions{}.minDihedralDegrees)) + ")");
  sub->add_option("--edge-radius", options->reentrant.radius,
                  "Radius of the 2x patch around re-entrant edges, voxels (default " +
                      std::to_string(int(ReentrantPatchOptions{}.radius)) + ")");
  sub->add_option("--edge-budget", options->reentrant.maxFineUnknownsRatio,
                  "Skip the 2x patch when its unknowns would exceed this many times the grid's (default " +
                      std::to_string(int(ReentrantPatchOptions{}.maxFineUnknownsRatio)) + ")");
  addAdaptiveOptions(*sub, options->adaptive);
  sub->add_option("--vertices", options->vertices,
                  "A partial bake of cage vertices A-B (0-based, both included) or of part i/n (0-based, balanced "
                  "by solver blocks), for cagebake merge (docs/farm.md)");
  sub->add_option("--controls", options->controls,
                  "Interior control handles (JSON points and polylines inside the cage, docs/handles.md): each handle "
                  "vertex gets a weight grid after the cage's");
  sub->add_flag("--allow-inexact", options->allowInexact, "Write the bake even if a vertex misses its residual target or the weights their accuracy check");
  addCommonOptions(*sub, options->common);
  sub->callback([options, &exitCode] { exitCode = runBake(*options); });
}

}  // namespace cagebake::cli
