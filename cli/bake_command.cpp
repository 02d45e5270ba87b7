// cagebake bake CAGE -o BAKE.vdb [--resolution N] [--tolerance T] ...
#include <sys/resource.h>
#include <sys/stat.h>

#include <cmath>
#include <memory>

#include "cagebake/bake/bake_writer.h"
#include "cagebake/grids/atomic_file.h"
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
  bool noEdgeRefinement = false;
};

double peakRssBytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) * 1024.0;  // Linux reports KiB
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

  const Cage cage = loadCageAndWarn(o.common, o.cage);
  for (const std::string& w : cageWarnings(cage)) warn(o.common, o.cage, w);

  HarmonicBakeOptions options;
  options.resolution = o.resolution;
  options.tolerance = o.tolerance;
  options.maxIterations = o.maxIterations;
  options.refineReentrant = !o.noEdgeRefinement;
  // What became of the re-entrant-edge patch, for --json (solver.refined says what it did).
  std::string edgeRefinement = o.noEdgeRefinement ? "off" : "on";
  const BakeDomain domain = makeBakeDomain(cage, options.resolution, options.margin);
  // Blocks of fewer cage vertices need less memory (the weights do not change): take the widest
  // that fits the limit, and refuse only when one vertex at a time does not. The limit is on the
  // whole process: the bake gets what the process itself (libraries, OpenVDB's and TBB's
  // start-up: 42-46 MB measured) leaves of it.
  constexpr double kProcessBytes = 48.0 * 1024 * 1024;
  const double budget = double(memoryLimit) - kProcessBytes;
  const double fixedBytes = double(estimateBakeGridBytes(cage, domain)) + kProcessBytes;  // grids + process
  // The re-entrant-edge patch only improves accuracy: it is the first thing given up for memory.
  const double withPatch = double(estimateHarmonicBakeBytes(cage, domain, options)) + fixedBytes;
  if (options.refineReentrant && withPatch > double(memoryLimit)) {
    say(o.common, "memory: no refined patch around re-entrant edges (with it the bake would need about " + formatBytes(withPatch) +
                      ", over the limit of " + formatBytes(double(memoryLimit)) + ")");
    options.refineReentrant = false;
    edgeRefinement = "dropped for memory";
  }
  const double widest = double(estimateHarmonicBakeBytes(cage, domain, options)) + fixedBytes;
  const int lanes = widestBlockWithin(cage, domain, options, fixedBytes, double(memoryLimit));
  if (lanes == 0) {
    HarmonicBakeOptions single = options;
    single.blockLanes = 1;
    const double least = double(estimateHarmonicBakeBytes(cage, domain, single)) + fixedBytes;
    const int fitting = budget > 0.0 ? highestResolutionWithin(cage, options, budget) : 0;
    throw Error(ExitCode::Resources, o.cage,
                "a bake at resolution " + std::to_string(o.resolution) + " (" + std::to_string(domain.dims[0]) + " x " +
                    std::to_string(domain.dims[1]) + " x " + std::to_string(domain.dims[2]) + " samples, " +
                    std::to_string(cage.vertexCount()) + " weight grids) needs about " + formatBytes(least) +
                    " even solving one cage vertex at a time, over the limit of " + formatBytes(double(memoryLimit)),
                fitting > 0 ? "--resolution " + std::to_string(fitting) + " fits (memory grows with the cube of the resolution), or raise --max-memory"
                            : std::string("raise --max-memory: not even --resolution " + std::to_string(kMinResolution) + " fits"));
  }
  const int requested = harmonicBlockWidth(cage, options);
  if (lanes < requested)
    say(o.common, "memory: solving " + (lanes == 1 ? std::string("one cage vertex") : std::to_string(lanes) + " cage vertices") +
                      " at a time (blocks of " +
                      std::to_string(requested) + " would need about " + formatBytes(widest) + ", over the limit of " +
                      formatBytes(double(memoryLimit)) + ")");
  options.blockLanes = lanes;
  const double estimate = double(estimateHarmonicBakeBytes(cage, domain, options)) + fixedBytes;

  BakeWriteOptions write;
  write.bake = options;
  write.pruneTolerance = o.prune;
  write.allowInexact = o.allowInexact;
  write.toolVersion = CAGEBAKE_VERSION;
  BakeWriteResult result;
  {
    Progress progress(o.common, "bake: cage vertices solved", cage.vertexCount(), "iterations in the last block");
    write.bake.progress = [&](int done, int, int iterations) {
      progress.counter()->store(std::size_t(done));
      progress.detail()->store(iterations);
    };
    result = writeHarmonicBake(cage, o.cage, o.output, write);
    progress.finish();
  }
  if (!result.inexactMessage.empty()) warn(o.common, o.cage, result.inexactMessage + " (--allow-inexact: written anyway)");
  const HarmonicBake& bake = result.bake;
  if (!bake.stats.refinementError.empty())
    warn(o.common, o.cage, "the refined patch around re-entrant edges could not be built (" + bake.stats.refinementError +
                               "); baked on the plain grid");
  const BakeGridLayout& layout = result.metadata.layout;
  struct stat st {};
  const double fileBytes = ::stat(o.output.c_str(), &st) == 0 ? double(st.st_size) : 0.0;
  nlohmann::json solver = nlohmann::json::parse(result.metadata.statsJson);
  solver["seconds"] = {{"voxelize", bake.stats.secondsVoxelize}, {"system", bake.stats.secondsSystem},
                       {"buffers", bake.stats.secondsBuffers}, {"solve", bake.stats.secondsSolve},       {"band", bake.stats.secondsBand}, {"refine", bake.stats.secondsRefine},
                       {"grids", result.secondsGrids},
                       {"sdf", result.secondsSdf},               {"write", result.secondsWrite}};
  const BakeMetadata& meta = result.metadata;

  say(o.common, "baked " + std::to_string(cage.vertexCount()) + " harmonic coordinates on " +
                    std::to_string(bake.stats.unknowns) + " interior voxels (" + std::to_string(bake.stats.maxIterations) +
                    " iterations) in " + std::to_string(clock.seconds()) + " s -> " + o.output);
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
                       {"block_lanes", lanes},
                       {"edge_refinement", edgeRefinement},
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
                  "Accuracy asked of the weights; the solver stops each vertex at 1e-3 x this relative residual (default 1e-6)");
  sub->add_option("--max-iterations", options->maxIterations, "CG iteration cap per block of vertices (default 200)");
  sub->add_option("--prune", options->prune, "Weights with |w| below this are not stored (default 1e-9)");
  sub->add_option("--max-memory", options->maxMemory, "Refuse above this estimate (default: 75% of RAM), e.g. 2G");
  sub->add_flag("--no-edge-refinement", options->noEdgeRefinement,
                "Solve on the plain grid only, without the 2x patch around re-entrant edges (faster, less accurate near them)");
  sub->add_flag("--allow-inexact", options->allowInexact, "Write the bake even if a vertex misses its residual target or the weights their accuracy check");
  addCommonOptions(*sub, options->common);
  sub->callback([options, &exitCode] { exitCode = runBake(*options); });
}

}  // namespace cagebake::cli
