// `cagebake bake` as a library call (bake_pipeline.h).
#include "cagebake/bake/bake_pipeline.h"

#include <cctype>
#include <cstdio>
#include <memory>
#include <string>

#include "cagebake/bake/control_handles.h"
#include "cagebake/bake/partial_bake.h"
#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/byte_size.h"
#include "cagebake/grids/error.h"

namespace cagebake {
namespace {

bool endsInVdb(const std::string& path) {
  if (path.size() <= 4 || path[path.size() - 4] != '.') return false;
  for (std::size_t i = 0; i < 3; ++i)
    if (std::tolower(static_cast<unsigned char>(path[path.size() - 3 + i])) != "vdb"[i]) return false;
  return true;
}

// The process itself (libraries, OpenVDB's and TBB's start-up: 42-46 MB measured): the bake
// gets what it leaves of the limit.
constexpr double kProcessBytes = 48.0 * 1024 * 1024;

struct MemoryPlan {
  HarmonicBakeOptions options;  // blockLanes and refineReentrant decided
  std::string edgeRefinement;
  double estimate = 0.0;
};

[[noreturn]] void refuseForMemory(const Cage& cage, const std::string& cageName, const BakeDomain& domain,
                                  const HarmonicBakeOptions& options, double fixedBytes, double limit) {
  HarmonicBakeOptions single = options;
  single.blockLanes = 1;
  const double least = double(estimateHarmonicBakeBytes(cage, domain, single)) + fixedBytes;
  const double budget = limit - kProcessBytes;
  const int fitting = budget > 0.0 ? highestResolutionWithin(cage, options, budget) : 0;
  throw Error(ExitCode::Resources, cageName,
              "a bake at resolution " + std::to_string(options.resolution) + " (" + std::to_string(domain.dims[0]) + " x " +
                  std::to_string(domain.dims[1]) + " x " + std::to_string(domain.dims[2]) + " samples, " +
                  std::to_string(cage.vertexCount()) + " weight grids) needs about " + formatBytes(least) +
                  " even solving one cage vertex at a time, over the limit of " + formatBytes(limit),
              fitting > 0 ? "resolution " + std::to_string(fitting) +
                                " fits (memory grows with the cube of the resolution), or raise the memory limit"
                          : "raise the memory limit: not even resolution " + std::to_string(kMinResolution) + " fits",
              {"resolution", "max-memory"});
}

// Blocks of fewer cage vertices need less memory (the weights do not change): the widest that
// fits the limit; the re-entrant-edge patch only improves accuracy, so it goes first.
MemoryPlan planMemory(const Cage& cage, const std::string& cageName, const HarmonicFileOptions& o) {
  MemoryPlan plan;
  HarmonicBakeOptions& options = plan.options;
  options = harmonicBakeOptionsOf(o);
  plan.edgeRefinement = o.edgeRefinement ? "on" : "off";
  const double limit = double(o.maxMemoryBytes ? o.maxMemoryBytes : defaultMemoryLimit());
  auto note = [&](const std::string& line) {
    if (o.note) o.note(line);
  };
  const BakeDomain domain = makeBakeDomain(cage, options.resolution, options.margin);
  // grids + the table section written beside them + process
  const double fixedBytes = double(estimateBakeGridBytes(cage, domain)) + double(estimateBakeTableBytes(cage, domain)) + kProcessBytes;
  const double withPatch = double(estimateHarmonicBakeBytes(cage, domain, options)) + fixedBytes;
  if (options.refineReentrant && withPatch > limit) {
    note("memory: no refined patch around re-entrant edges (with it the bake would need about " + formatBytes(withPatch) +
         ", over the limit of " + formatBytes(limit) + ")");
    options.refineReentrant = false;
    plan.edgeRefinement = "dropped for memory";
  }
  const double widest = double(estimateHarmonicBakeBytes(cage, domain, options)) + fixedBytes;
  const int lanes = widestBlockWithin(cage, domain, options, fixedBytes, limit);
  if (lanes == 0) refuseForMemory(cage, cageName, domain, options, fixedBytes, limit);
  const int requested = harmonicBlockWidth(cage, options);
  if (lanes < requested)
    note("memory: solving " + (lanes == 1 ? std::string("one cage vertex") : std::to_string(lanes) + " cage vertices") +
         " at a time (blocks of " + std::to_string(requested) + " would need about " + formatBytes(widest) +
         ", over the limit of " + formatBytes(limit) + ")");
  options.blockLanes = lanes;
  plan.estimate = double(estimateHarmonicBakeBytes(cage, domain, options)) + fixedBytes;
  return plan;
}

// What a partial bake records of the edge refinement: the plan's word, and the patch's options
// when they are not the defaults, so that parts baked with other options do not merge.
std::string edgeRefinementIdentity(const MemoryPlan& plan, const ReentrantPatchOptions& r) {
  const ReentrantPatchOptions d;
  if (plan.edgeRefinement != "on" ||
      (r.minDihedralDegrees == d.minDihedralDegrees && r.radius == d.radius && r.maxFineUnknownsRatio == d.maxFineUnknownsRatio))
    return plan.edgeRefinement;
  char text[128];
  std::snprintf(text, sizeof text, "on (dihedral %.17g, radius %.17g, budget %.17g)", r.minDihedralDegrees, r.radius,
                r.maxFineUnknownsRatio);
  return text;
}

}  // namespace

HarmonicBakeOptions harmonicBakeOptionsOf(const HarmonicFileOptions& o) {
  HarmonicBakeOptions options;
  options.resolution = o.resolution;
  options.tolerance = o.tolerance;
  options.maxIterations = o.maxIterations;
  options.refineReentrant = o.edgeRefinement;
  options.reentrant = o.reentrant;
  options.progress = o.progress;
  options.interrupter = o.interrupter;
  return options;
}

void checkHarmonicFileOptions(const std::string& output, const HarmonicFileOptions& o) {
  if (!endsInVdb(output))
    throw Error(ExitCode::Usage, output, "a bake is written as OpenVDB: the output must end in .vdb");
  if (!(o.tolerance > 0.0 && o.tolerance < 1.0))
    throw Error(ExitCode::Usage, "--tolerance", "must be in (0, 1), got " + std::to_string(o.tolerance));
  if (o.resolution < kMinResolution || o.resolution > kMaxResolution)
    throw Error(ExitCode::Usage, "--resolution",
                "must be in [" + std::to_string(kMinResolution) + ", " + std::to_string(kMaxResolution) + "], got " +
                    std::to_string(o.resolution));
  if (o.maxIterations < 1) throw Error(ExitCode::Usage, "--max-iterations", "must be >= 1");
  if (!(o.prune >= 0.0 && o.prune < 1e-3)) throw Error(ExitCode::Usage, "--prune", "must be in [0, 1e-3)");
  const ReentrantPatchOptions& r = o.reentrant;
  if (!(r.minDihedralDegrees > 180.0 && r.minDihedralDegrees < 360.0))
    throw Error(ExitCode::Usage, "--edge-dihedral", "must be in (180, 360) degrees");
  if (!(r.radius >= 3.0 && r.radius <= 32.0)) throw Error(ExitCode::Usage, "--edge-radius", "must be in [3, 32] voxels");
  if (!(r.maxFineUnknownsRatio >= 0.0)) throw Error(ExitCode::Usage, "--edge-budget", "must be >= 0");
}

HarmonicFileResult bakeHarmonicFile(const Cage& cageIn, const std::string& cageName, const std::string& output,
                                    const HarmonicFileOptions& oIn) {
  checkHarmonicFileOptions(output, oIn);
  checkOutputWritable(output, {cageName});
  std::unique_ptr<ControlCage> controls;  // interior control handles (docs/handles.md)
  HarmonicFileOptions o = oIn;
  if (!o.controls.empty()) {
    controls = std::make_unique<ControlCage>(loadControlCage(cageIn, o.controls, o.resolution));
    o.edgeRefinement = false;  // the patch's finer grid knows no handles
  }
  const Cage& cage = controls ? controls->control : cageIn;
  MemoryPlan plan = planMemory(cage, cageName, o);
  if (controls) plan.edgeRefinement = "off (control handles)";

  HarmonicFileResult result;
  result.blockLanes = plan.options.blockLanes;
  result.edgeRefinement = plan.edgeRefinement;
  result.estimatedBytes = plan.estimate;
  BakeWriteOptions write;
  write.bake = plan.options;  // with o's progress and interrupter (harmonicBakeOptionsOf)
  write.pruneTolerance = o.prune;
  write.allowInexact = o.allowInexact;
  write.toolVersion = o.toolVersion;
  if (controls) {
    write.bake.handles = &controls->handles;
    write.bake.handlesPath = o.controls;
  }
  if (!o.vertices.empty()) {  // a partial bake (partial_bake.h): the whole bake's blocks and plan
    const VertexRange range = parseVertexRange(o.vertices, int(cage.vertexCount()), plan.options.blockLanes);
    write.partial = true;
    write.bake.firstVertex = range.first;
    write.bake.lastVertex = range.last;
    write.partBake = partBakeIdentity(o.toolVersion, cageFingerprint(cage), int(cage.vertexCount()), o.resolution,
                                      o.tolerance, o.maxIterations, o.prune, edgeRefinementIdentity(plan, o.reentrant),
                                      plan.options.blockLanes,
                                      o.allowInexact, controls ? controlHandlesIdentity(controls->handles) : std::string());
  }
  result.write = writeHarmonicBake(cage, cageName, output, write);
  if (!result.write.inexactMessage.empty())
    result.warnings.push_back(result.write.inexactMessage + " (--allow-inexact: written anyway)");
  if (!result.write.bake.stats.refinementError.empty())
    result.warnings.push_back("the refined patch around re-entrant edges could not be built (" +
                              result.write.bake.stats.refinementError + "); baked on the plain grid");
  return result;
}

HarmonicFilePlan planHarmonicFile(const Cage& cageIn, const std::string& cageName, const HarmonicFileOptions& oIn) {
  std::unique_ptr<ControlCage> controls;  // as bakeHarmonicFile: the control cage, no patch
  HarmonicFileOptions o = oIn;
  if (!o.controls.empty()) {
    controls = std::make_unique<ControlCage>(loadControlCage(cageIn, o.controls, o.resolution));
    o.edgeRefinement = false;
  }
  const Cage& cage = controls ? controls->control : cageIn;
  MemoryPlan plan = planMemory(cage, cageName, o);
  if (controls) plan.edgeRefinement = "off (control handles)";
  const BakeDomain domain = makeBakeDomain(cage, o.resolution);
  return {plan.options.blockLanes, plan.edgeRefinement, plan.estimate, double(estimateBakeGridBytes(cage, domain)),
          int(cage.vertexCount())};
}

}  // namespace cagebake
