// cagebake bind CAGE MODEL -o WEIGHTS --method mvc|green|pmvc [--outside extend|error] [--pmvc-samples N]
// cagebake bind BAKE.vdb MODEL -o WEIGHTS [--outside error|nearest|mvc] [--max-influences K]
#include <sys/resource.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "cagebake/bake/positive_mean_value.h"
#include "cagebake/bind/closed_form_bind.h"
#include "cagebake/bind/harmonic_outside.h"
#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/number_text.h"
#include "cagebake/grids/weights_checks.h"
#include "cagebake/grids/weights_file.h"
#include "cagebake/runtime/binder.h"
#include "cagebake/runtime/harmonic_bake_file.h"
#include "cli_support.h"

namespace cagebake::cli {
namespace {

struct BindOptions {
  CommonOptions common;
  std::string cage, model, output, method, outside, maxMemory;
  int maxInfluences = 0;
  bool maxInfluencesGiven = false;
  long long pmvcSamples = PositiveMeanValueCoordinates::kDefaultSamples;
  bool pmvcSamplesGiven = false;
  std::string influenceChoice = "auto";
};

// A loaded bake: the grids while they are read, then the flat table (measured peak of the whole
// bind from the 128 bakes of the QMVC models: 4.2 to 4.8 bytes per byte of file, 10.5 for the
// smallest, 9.7 MB, where the process's fixed ~50 MB dominate).
constexpr double kBakeBytesPerFileByte = 5.0;
// A bake with a table section (docs/formats.md): the section is mapped, not decoded (the Ogre's
// 128 bake, 117 MB: peak 157 MB for the whole bind, 1.34 bytes per byte of file).
constexpr double kTableBakeBytesPerFileByte = 1.5;
// A harmonic bake: a name ending in .vdb, or a file that starts with the OpenVDB magic.
bool isBake(const std::string& path) { return hasExtension(path, "vdb") || hasOpenVdbMagic(path); }

// User + system seconds of the whole process so far (all threads): the open's CPU cost, which
// another process's load on the machine disturbs far less than its wall time.
double processCpuSeconds() {
  struct rusage u {};
  ::getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double fileBytes(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? double(st.st_size) : 0.0;
}

// Harmonic weights sampled from a bake (docs/runtime.md): no solve.
int runBindFromBake(const BindOptions& o, Stopwatch& clock) {
  if (!o.method.empty())
    throw Error(ExitCode::Usage, "--method",
                "a harmonic bake is bound with harmonic coordinates; --method is for binding to a cage mesh");
  if (o.pmvcSamplesGiven)
    throw Error(ExitCode::Usage, "--pmvc-samples", "--pmvc-samples applies to --method pmvc (binding to a cage mesh)");
  const std::string outside = o.outside.empty() ? "nearest" : o.outside;
  if (outside == "extend")
    throw Error(ExitCode::Usage, "--outside",
                "--outside extend is for Green coordinates; a harmonic bake takes error, nearest or mvc");
  if (o.maxInfluencesGiven && o.maxInfluences < 1)
    throw Error(ExitCode::Usage, "--max-influences", "must be at least 1, got " + std::to_string(o.maxInfluences));
  const std::uint64_t memoryLimit = o.maxMemory.empty() ? defaultMemoryLimit() : parseBytes(o.maxMemory, "--max-memory");
  checkOutputWritable(o.output, {o.cage, o.model});

  // Cheap checks first: the metadata (format, version, cage), then the model.
  const BakeMetadata meta = readHarmonicBakeMetadata(o.cage);
  PolygonMesh model = readMeshAndWarn(o.common, o.model);
  const std::size_t points = model.points.size(), vertices = meta.cageVertices.size();
  const std::size_t columns = o.maxInfluences > 0 ? std::min<std::size_t>(vertices, std::size_t(o.maxInfluences)) : vertices;
  const double perFileByte = meta.tableVersion > 0 ? kTableBakeBytesPerFileByte : kBakeBytesPerFileByte;
  const double needed = perFileByte * fileBytes(o.cage) + estimateClosedFormBindBytes(points, columns);
  if (needed > double(memoryLimit))
    throw Error(ExitCode::Resources, o.model,
                "binding " + std::to_string(points) + " points from a bake of " + formatBytes(fileBytes(o.cage)) +
                    " needs about " + formatBytes(needed) + ", over the limit of " + formatBytes(double(memoryLimit)),
                "raise --max-memory or bind the model in parts");

  Stopwatch openClock;
  const double openCpuStart = processCpuSeconds();
  const HarmonicBakeFile bake = HarmonicBakeFile::open(o.cage);
  const double openSeconds = openClock.seconds(), openCpuSeconds = processCpuSeconds() - openCpuStart;

  HarmonicBindOptions options;
  options.outside = outside == "error" ? OutsidePolicy::Error : outside == "mvc" ? OutsidePolicy::Defer : OutsidePolicy::Nearest;
  options.maxInfluences = o.maxInfluences > 0 ? o.maxInfluences : 0;
  options.influenceChoice = influenceChoiceNamed(o.influenceChoice);
  options.pointsName = o.model;
  options.bakeName = o.cage;
  HarmonicBindReport report;
  Stopwatch bindClock;
  BoundWeights bound;
  {
    // The runtime's bind, then (--outside mvc) mean value coordinates for the points outside
    // (bind/harmonic_outside.h, as the Python module's bind).
    Progress progress(o.common, "bind", points);
    options.progress = progress.counter();
    bound = bindHarmonicWithOutside(bake, std::move(model), options, &report);
    progress.finish();
  }
  const double bindSeconds = bindClock.seconds();
  if (report.outside)
    warn(o.common, o.model,
         std::to_string(report.outside) + " points outside the cage " +
             (outside == "mvc" ? "got mean value coordinates (--outside mvc)"
                               : "got the weights of the nearest inside sample (--outside nearest)"));
  if (report.missingCorners)
    warn(o.common, o.model,
         std::to_string(report.missingCorners) + " points inside the cage had a cell corner without weights in the bake "
                                                 "(renormalised over the other corners)");

  const std::string wild = wildWeightWarning(bound);
  if (!wild.empty()) warn(o.common, o.model, wild);
  if (isCsvPath(o.output)) writeWeightsCsv(o.output, bound);
  else writeWeightsFile(o.output, bound);

  const WeightChecks checks = checkWeights(bound);
  say(o.common, "bound " + std::to_string(points) + " points to " + std::to_string(vertices) +
                    " cage vertices with harmonic coordinates (bake, no solve) in " + std::to_string(bindSeconds) +
                    " s -> " + o.output);
  printJson(o.common, {{"command", "bind"},
                       {"method", "harmonic"},
                       {"cage", o.cage},
                       {"bake", o.cage},
                       {"model", o.model},
                       {"output", o.output},
                       {"cage_vertices", vertices},
                       {"cage_triangles", meta.cageTriangles.size()},
                       {"cage_fingerprint", bound.cageFingerprint},
                       {"points", points},
                       {"outside_policy", outside},
                       {"points_outside", report.outside},
                       {"points_extended", outside == "error" ? 0 : report.outside},
                       {"points_near_surface", report.nearSurface},
                       {"points_missing_corners", report.missingCorners},
                       {"points_classified_exactly", report.exactTests},
                       {"max_influences", options.maxInfluences},
                       {"influence_choice", o.influenceChoice},
                       {"influence_choice_used",
                        options.maxInfluences > 0
                            ? influenceChoiceName(resolveInfluenceChoice(options.influenceChoice, vertices, options.maxInfluences))
                            : "none"},
                       {"threshold", options.threshold},
                       {"vertex_weight_nonzeros", bound.vertexWeights.nonZeros()},
                       {"max_unity_error", checks.maxUnityError},
                       {"max_linear_error_relative", checks.maxLinearError},
                       {"max_linear_error_inside_relative", checks.maxLinearErrorUnextended},
                       {"min_weight", checks.minWeight},
                       {"max_weight", checks.maxWeight},
                       {"bake_valued_samples", bake.stats().valuedSamples},
                       {"bake_table", bake.stats().table},
                       {"seconds_open", openSeconds},
                       {"seconds_open_read", bake.stats().secondsRead},
                       {"seconds_open_table", bake.stats().secondsTable},
                       {"seconds_open_checksums_cpu", bake.stats().secondsChecksum},
                       {"seconds_open_cpu", openCpuSeconds},
                       {"seconds", bindSeconds},
                       {"seconds_total", clock.seconds()}});
  return 0;
}

int runBind(const BindOptions& o) {
  const auto threads = limitThreads(o.common);
  Stopwatch clock;
  if (isBake(o.cage)) return runBindFromBake(o, clock);
  if (o.maxInfluencesGiven)
    throw Error(ExitCode::Usage, "--max-influences", "--max-influences applies to binding from a harmonic bake (.vdb)");
  if (o.pmvcSamplesGiven && o.method != "pmvc")
    throw Error(ExitCode::Usage, "--pmvc-samples", "--pmvc-samples applies to --method pmvc");
  if (o.pmvcSamples < PositiveMeanValueCoordinates::kMinSamples || o.pmvcSamples > PositiveMeanValueCoordinates::kMaxSamples)
    throw Error(ExitCode::Usage, "--pmvc-samples",
                "must be in [" + std::to_string(PositiveMeanValueCoordinates::kMinSamples) + ", " +
                    std::to_string(PositiveMeanValueCoordinates::kMaxSamples) + "], got " + std::to_string(o.pmvcSamples));
  if (o.outside == "nearest" || o.outside == "mvc")
    throw Error(ExitCode::Usage, "--outside",
                "--outside " + o.outside + " applies to binding from a harmonic bake (.vdb); Green takes extend or error");
  if (o.method.empty())
    throw Error(ExitCode::Usage, o.cage, "--method is required when binding to a cage mesh", "--method mvc|green|pmvc");
  const bool green = o.method == "green", positive = o.method == "pmvc";
  const std::string outside = o.outside.empty() ? (green ? "extend" : "") : o.outside;
  if (!green && !outside.empty())
    throw Error(ExitCode::Usage, "--outside",
                "mean value coordinates are defined everywhere and take no --outside policy");
  const std::uint64_t memoryLimit = o.maxMemory.empty() ? defaultMemoryLimit() : parseBytes(o.maxMemory, "--max-memory");
  checkOutputWritable(o.output, {o.cage, o.model});

  const Cage cage = loadCageAndWarn(o.common, o.cage);
  for (const std::string& w : cageWarnings(cage)) warn(o.common, o.cage, w);
  PolygonMesh model = readMeshAndWarn(o.common, o.model);
  const std::size_t points = model.points.size();
  const std::size_t columns = cage.vertexCount() + (green ? cage.triangleCount() : 0);
  const double needed = estimateClosedFormBindBytes(points, columns);
  if (needed > double(memoryLimit))
    throw Error(ExitCode::Resources, o.model,
                "binding " + std::to_string(points) + " points to " + std::to_string(columns) +
                    " cage coordinates needs about " + formatBytes(needed) + ", over the limit of " +
                    formatBytes(double(memoryLimit)),
                "raise --max-memory or bind the model in parts");

  // The library's binds (bind/closed_form_bind.h), as the Python module's bind_mean_value and
  // bind_green: reach check, outside policy, flags.
  ClosedFormBindOptions options;
  options.outside = outside == "error" ? GreenOutside::Error : GreenOutside::Extend;
  options.modelName = o.model;
  options.cageName = o.cage;
  ClosedFormBindReport report;
  BoundWeights bound;
  {
    Progress progress(o.common, "bind", points);
    options.progress = progress.counter();
    bound = green      ? bindGreen(cage, std::move(model), options, &report)
            : positive ? bindPositiveMeanValue(cage, std::move(model), std::uint32_t(o.pmvcSamples), options, &report)
                       : bindMeanValue(cage, std::move(model), options, &report);
    progress.finish();
  }
  const double bindSeconds = clock.seconds();
  const std::size_t extended = report.extended, nearSurface = report.nearSurface;
  if (extended && positive)
    warn(o.common, o.model,
         std::to_string(extended) + " points outside the cage got positive mean value coordinates of the faces seen "
                                    "from outside (flagged extended)");
  else if (extended)
    warn(o.common, o.model, std::to_string(extended) + " points outside the cage were extended (--outside extend)");

  if (isCsvPath(o.output)) writeWeightsCsv(o.output, bound);
  else writeWeightsFile(o.output, bound);

  const WeightChecks checks = checkWeights(bound);
  say(o.common, "bound " + std::to_string(points) + " points to " + std::to_string(cage.vertexCount()) +
                    " cage vertices with " + o.method + " in " + std::to_string(bindSeconds) + " s -> " + o.output);
  nlohmann::json extra = nlohmann::json::object();
  if (positive)
    extra = {{"pmvc_samples", o.pmvcSamples}, {"pmvc_error_bound", report.errorBound}, {"pmvc_rays", report.rays}};
  nlohmann::json summary = {{"command", "bind"},
                       {"method", o.method},
                       {"cage", o.cage},
                       {"model", o.model},
                       {"output", o.output},
                       {"cage_vertices", cage.vertexCount()},
                       {"cage_triangles", cage.triangleCount()},
                       {"cage_fingerprint", bound.cageFingerprint},
                       {"points", points},
                       {"outside_policy", outside.empty() ? "none" : outside},
                       {"points_extended", extended},
                       {"points_near_surface", nearSurface},
                       {"max_unity_error", checks.maxUnityError},
                       {"max_linear_error_relative", checks.maxLinearError},
                       {"min_weight", checks.minWeight},
                       {"max_weight", checks.maxWeight},
                       {"seconds", bindSeconds},
                       {"seconds_total", clock.seconds()}};
  summary.update(extra);
  printJson(o.common, summary);
  return 0;
}

}  // namespace

void registerBind(CLI::App& app, int& exitCode) {
  auto options = std::make_shared<BindOptions>();
  CLI::App* sub = app.add_subcommand("bind", "Bind a model to a cage: coordinates at every model vertex");
  sub->add_option("cage", options->cage, "Rest cage mesh, or a harmonic bake (.vdb) from 'cagebake bake'")->required();
  sub->add_option("model", options->model, "Model mesh or .xyz point list")->required();
  sub->add_option("-o,--output", options->output, "Weights file (binary; .csv for dense text)")->required();
  sub->add_option("--method", options->method,
                  "Closed-form coordinates: mvc, green or pmvc (positive mean value coordinates)")
      ->check(CLI::IsMember({"mvc", "green", "pmvc"}));
  CLI::Option* pmvcSamples = sub->add_option(
      "--pmvc-samples", options->pmvcSamples,
      "pmvc: sphere resolution N; visibility is exact except in leaves of 4 pi / N sr (default " +
          std::to_string(PositiveMeanValueCoordinates::kDefaultSamples) + ")");
  sub->add_option("--outside", options->outside,
                  "Points outside the cage. Green: extend (default) or error; bake: nearest (default), mvc or error")
      ->check(CLI::IsMember({"extend", "error", "nearest", "mvc"}));
  CLI::Option* influences = sub->add_option("--max-influences", options->maxInfluences,
                                            "Bake: keep at most K weights per point (default: all), chosen by --influence-choice");
  sub->add_option("--influence-choice", options->influenceChoice,
                  "With --max-influences: auto (default: fit where the cage has >= 4K vertices, else largest), fit "
                  "(the K largest refitted to reproduce the point) or largest (the K largest, renormalised)")
      ->check(CLI::IsMember({"auto", "fit", "largest"}));
  sub->add_option("--max-memory", options->maxMemory, "Refuse above this estimate (default: 75% of RAM), e.g. 2G");
  addCommonOptions(*sub, options->common);
  sub->callback([options, influences, pmvcSamples, &exitCode] {
    options->maxInfluencesGiven = influences->count() > 0;
    options->pmvcSamplesGiven = pmvcSamples->count() > 0;
    exitCode = runBind(*options);
  });
}

}  // namespace cagebake::cli
