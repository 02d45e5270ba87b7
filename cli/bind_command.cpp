// cagebake bind CAGE MODEL -o WEIGHTS --method mvc|green [--outside extend|error]
// cagebake bind BAKE.vdb MODEL -o WEIGHTS [--outside error|nearest|mvc] [--max-influences K]
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "cagebake/bake/closed_form_reach.h"
#include "cagebake/bake/green.h"
#include "cagebake/bake/mean_value.h"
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
};

// A loaded bake: the grids while they are read, then the flat table (measured peak of the whole
// bind from the 128 bakes of the QMVC models: 4.2 to 4.8 bytes per byte of file, 10.5 for the
// smallest, 9.7 MB, where the process's fixed ~50 MB dominate).
constexpr double kBakeBytesPerFileByte = 5.0;
// How far outside [0, 1] a bound harmonic weight may go before bind warns (resolved cages: ~0.1).
constexpr double kWildWeightMargin = 0.5;

// Harmonic weights far outside [0, 1] at points inside the cage come from the band's linear
// extrapolation across a feature thinner than about half a voxel (docs/harmonic.md "Exterior
// band"); say so, with the cure.
void warnAboutWildWeights(const BindOptions& o, const BoundWeights& bound) {
  std::size_t wild = 0;
  double lo = 0.0, hi = 1.0;
  const SparseRows& w = bound.vertexWeights;
  for (std::size_t p = 0; p < w.rows(); ++p) {
    if (bound.pointFlags[p] & kPointExtended) continue;
    bool out = false;
    for (std::uint64_t e = w.offsets[p]; e < w.offsets[p + 1]; ++e) {
      lo = std::min(lo, w.values[e]);
      hi = std::max(hi, w.values[e]);
      out = out || w.values[e] < -kWildWeightMargin || w.values[e] > 1.0 + kWildWeightMargin;
    }
    wild += out;
  }
  if (!wild) return;
  const std::string range = formatDouble(lo, 3) + " to " + formatDouble(hi, 3);
  warn(o.common, o.model,
       std::to_string(wild) + " points inside the cage got weights outside [-0.5, 1.5] (" + range +
           "): the cage is thinner than a voxel of the bake near them; rebake with a higher --resolution");
}

// Dense rows while computing plus the sparse copy in the file image.
double estimateBytes(std::size_t points, std::size_t columns) {
  return double(points) * double(columns) * (8.0 + 8.0 + 4.0) * 1.1 + double(points) * 64.0;
}

// Every value is finite, or this is a bug: never write NaN weights (points beyond the reach
// of the closed forms are refused before they are computed).
void requireFinite(const std::vector<double>& values, std::size_t columns, const std::string& what,
                   const std::string& model, const std::vector<std::uint32_t>* ids = nullptr) {
  for (std::size_t k = 0; k < values.size(); ++k)
    if (!std::isfinite(values[k])) {
      const std::size_t p = k / columns;
      throw Error(ExitCode::Internal, model,
                  "internal error: non-finite " + what + " at point " + std::to_string(ids ? (*ids)[p] : p) +
                      " (a bug: please report it with the cage and model)");
    }
}

// Exit 65 for the first point beyond `reach` (closed_form_reach.h).
void requireWithinReach(const Cage& cage, const std::vector<Vec3>& at, const std::string& model, const char* method,
                        double reach, const std::vector<std::uint32_t>* ids = nullptr) {
  double away = 0.0;
  const std::int64_t p = firstPointBeyondReach(cage, at, reach, &away);
  if (p < 0) return;
  char text[320];
  std::snprintf(text, sizeof text,
                "model point %zu (%s, %s, %s) is %s cage diagonals from the cage's centre: %s lose precision beyond %s",
                ids ? std::size_t((*ids)[std::size_t(p)]) : std::size_t(p), formatDouble(at[std::size_t(p)].x, 6).c_str(),
                formatDouble(at[std::size_t(p)].y, 6).c_str(), formatDouble(at[std::size_t(p)].z, 6).c_str(),
                formatDouble(away, 4).c_str(), method, formatDouble(reach, 6).c_str());
  throw Error(ExitCode::DataError, model, text, "check the model's units and placement against the cage");
}

// A harmonic bake: a name ending in .vdb, or a file that starts with the OpenVDB magic.
bool isBake(const std::string& path) { return hasExtension(path, "vdb") || hasOpenVdbMagic(path); }

double fileBytes(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? double(st.st_size) : 0.0;
}

// Harmonic weights sampled from a bake (docs/runtime.md): no solve.
int runBindFromBake(const BindOptions& o, Stopwatch& clock) {
  if (!o.method.empty())
    throw Error(ExitCode::Usage, "--method",
                "a harmonic bake is bound with harmonic coordinates; --method is for binding to a cage mesh");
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
  const double needed = kBakeBytesPerFileByte * fileBytes(o.cage) + estimateBytes(points, columns);
  if (needed > double(memoryLimit))
    throw Error(ExitCode::Resources, o.model,
                "binding " + std::to_string(points) + " points from a bake of " + formatBytes(fileBytes(o.cage)) +
                    " needs about " + formatBytes(needed) + ", over the limit of " + formatBytes(double(memoryLimit)),
                "raise --max-memory or bind the model in parts");

  Stopwatch openClock;
  const HarmonicBakeFile bake = HarmonicBakeFile::open(o.cage);
  const double openSeconds = openClock.seconds();

  HarmonicBindOptions options;
  options.outside = outside == "error" ? OutsidePolicy::Error : outside == "mvc" ? OutsidePolicy::Defer : OutsidePolicy::Nearest;
  options.maxInfluences = o.maxInfluences > 0 ? o.maxInfluences : 0;
  options.pointsName = o.model;
  options.bakeName = o.cage;
  HarmonicBindReport report;
  Stopwatch bindClock;
  BoundWeights bound;
  {
    Progress progress(o.common, "bind", points);
    options.progress = progress.counter();
    bound = bindHarmonic(bake, std::move(model), options, &report);
    progress.finish();
  }
  std::vector<std::uint32_t> outsidePoints;
  for (std::size_t p = 0; p < points; ++p)
    if (bound.pointFlags[p] & kPointExtended) outsidePoints.push_back(std::uint32_t(p));
  if (options.outside == OutsidePolicy::Defer && !outsidePoints.empty()) {
    // Mean value coordinates of the bake's own rest cage for the points outside.
    const Cage cage = makeCage(TriangleMesh{meta.cageVertices, meta.cageTriangles}, o.cage);
    std::vector<Vec3> at;
    at.reserve(outsidePoints.size());
    for (std::uint32_t p : outsidePoints) at.push_back(bound.model.points[p]);
    requireWithinReach(cage, at, o.model, "mean value coordinates", kMeanValueReach, &outsidePoints);
    const std::vector<double> lambda = MeanValueCoordinates(cage).evaluate(at);
    requireFinite(lambda, vertices, "mean value coordinate", o.model, &outsidePoints);
    SparseRows rows;
    std::vector<std::uint32_t> scratch(vertices);
    for (std::size_t k = 0; k < at.size(); ++k)
      appendSparsifiedRow(lambda.data() + k * vertices, vertices, options.threshold, options.maxInfluences, rows,
                          scratch.data());
    bound.vertexWeights = spliceRows(bound.vertexWeights, outsidePoints, rows);
  }
  const double bindSeconds = bindClock.seconds();
  requireFinite(bound.vertexWeights.values, 1, "harmonic weight", o.model);
  if (report.outside)
    warn(o.common, o.model,
         std::to_string(report.outside) + " points outside the cage " +
             (outside == "mvc" ? "got mean value coordinates (--outside mvc)"
                               : "got the weights of the nearest inside sample (--outside nearest)"));
  if (report.missingCorners)
    warn(o.common, o.model,
         std::to_string(report.missingCorners) + " points inside the cage had a cell corner without weights in the bake "
                                                 "(renormalised over the other corners)");

  warnAboutWildWeights(o, bound);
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
                       {"threshold", options.threshold},
                       {"vertex_weight_nonzeros", bound.vertexWeights.nonZeros()},
                       {"max_unity_error", checks.maxUnityError},
                       {"max_linear_error_relative", checks.maxLinearError},
                       {"max_linear_error_inside_relative", checks.maxLinearErrorUnextended},
                       {"min_weight", checks.minWeight},
                       {"max_weight", checks.maxWeight},
                       {"bake_valued_samples", bake.stats().valuedSamples},
                       {"seconds_open", openSeconds},
                       {"seconds_open_read", bake.stats().secondsRead},
                       {"seconds_open_table", bake.stats().secondsTable},
                       {"seconds_open_checksums_cpu", bake.stats().secondsChecksum},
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
  if (o.outside == "nearest" || o.outside == "mvc")
    throw Error(ExitCode::Usage, "--outside",
                "--outside " + o.outside + " applies to binding from a harmonic bake (.vdb); Green takes extend or error");
  if (o.method.empty())
    throw Error(ExitCode::Usage, o.cage, "--method is required when binding to a cage mesh", "--method mvc|green");
  const bool green = o.method == "green";
  const std::string outside = o.outside.empty() ? (green ? "extend" : "") : o.outside;
  if (!green && !outside.empty())
    throw Error(ExitCode::Usage, "--outside",
                "mean value coordinates are defined everywhere and take no --outside policy");
  const std::uint64_t memoryLimit = o.maxMemory.empty() ? defaultMemoryLimit() : parseBytes(o.maxMemory, "--max-memory");
  checkOutputWritable(o.output, {o.cage, o.model});

  const Cage cage = loadCageAndWarn(o.common, o.cage);
  for (const std::string& w : cageWarnings(cage)) warn(o.common, o.cage, w);
  PolygonMesh model = readMeshAndWarn(o.common, o.model);
  if (green) requireWithinReach(cage, model.points, o.model, "Green coordinates", kGreenReach);
  else requireWithinReach(cage, model.points, o.model, "mean value coordinates", kMeanValueReach);
  const std::size_t points = model.points.size();
  const std::size_t columns = cage.vertexCount() + (green ? cage.triangleCount() : 0);
  const double needed = estimateBytes(points, columns);
  if (needed > double(memoryLimit))
    throw Error(ExitCode::Resources, o.model,
                "binding " + std::to_string(points) + " points to " + std::to_string(columns) +
                    " cage coordinates needs about " + formatBytes(needed) + ", over the limit of " +
                    formatBytes(double(memoryLimit)),
                "raise --max-memory or bind the model in parts");

  BoundWeights bound;
  bound.method = green ? WeightMethod::Green : WeightMethod::MeanValue;
  bound.cageVertices = cage.vertices;
  bound.cageTriangles = cage.triangles;
  bound.cageFingerprint = cageFingerprint(cage);
  bound.pointFlags.assign(points, kPointInside);
  std::size_t extended = 0, nearSurface = 0;
  {
    Progress progress(o.common, "bind", points);
    if (green) {
      const GreenCoordinates::Result r = GreenCoordinates(cage).evaluate(model.points, progress.counter());
      requireFinite(r.omega, cage.vertexCount(), "Green coordinate", o.model);
      requireFinite(r.psi, cage.triangleCount(), "Green face coordinate", o.model);
      for (std::size_t p = 0; p < points; ++p) {
        if (r.kinds[p] == PointKind::Outside) {
          if (outside == "error")
            throw Error(ExitCode::DataError, o.model,
                        "model point " + std::to_string(p) + " is outside the cage " + o.cage,
                        "fix the cage or bind with --outside extend");
          bound.pointFlags[p] = kPointExtended;
          ++extended;
        } else if (r.kinds[p] == PointKind::NearSurface) {
          bound.pointFlags[p] = kPointNearSurface;
          ++nearSurface;
        }
        bound.vertexWeights.appendDense(r.omega.data() + p * cage.vertexCount(), cage.vertexCount());
        bound.faceWeights.appendDense(r.psi.data() + p * cage.triangleCount(), cage.triangleCount());
      }
    } else {
      const std::vector<double> lambda = MeanValueCoordinates(cage).evaluate(model.points, progress.counter());
      requireFinite(lambda, cage.vertexCount(), "mean value coordinate", o.model);
      for (std::size_t p = 0; p < points; ++p) {
        bound.vertexWeights.appendDense(lambda.data() + p * cage.vertexCount(), cage.vertexCount());
        bound.faceWeights.offsets.push_back(0);
      }
    }
    progress.finish();
  }
  const double bindSeconds = clock.seconds();
  bound.model = std::move(model);
  if (extended) warn(o.common, o.model, std::to_string(extended) + " points outside the cage were extended (--outside extend)");

  if (isCsvPath(o.output)) writeWeightsCsv(o.output, bound);
  else writeWeightsFile(o.output, bound);

  const WeightChecks checks = checkWeights(bound);
  say(o.common, "bound " + std::to_string(points) + " points to " + std::to_string(cage.vertexCount()) +
                    " cage vertices with " + o.method + " in " + std::to_string(bindSeconds) + " s -> " + o.output);
  printJson(o.common, {{"command", "bind"},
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
                       {"seconds_total", clock.seconds()}});
  return 0;
}

}  // namespace

void registerBind(CLI::App& app, int& exitCode) {
  auto options = std::make_shared<BindOptions>();
  CLI::App* sub = app.add_subcommand("bind", "Bind a model to a cage: coordinates at every model vertex");
  sub->add_option("cage", options->cage, "Rest cage mesh, or a harmonic bake (.vdb) from 'cagebake bake'")->required();
  sub->add_option("model", options->model, "Model mesh or .xyz point list")->required();
  sub->add_option("-o,--output", options->output, "Weights file (binary; .csv for dense text)")->required();
  sub->add_option("--method", options->method, "Closed-form coordinates: mvc or green")
      ->check(CLI::IsMember({"mvc", "green"}));
  sub->add_option("--outside", options->outside,
                  "Points outside the cage. Green: extend (default) or error; bake: nearest (default), mvc or error")
      ->check(CLI::IsMember({"extend", "error", "nearest", "mvc"}));
  CLI::Option* influences = sub->add_option("--max-influences", options->maxInfluences,
                                            "Bake: keep the K largest weights per point, renormalised (default: all)");
  sub->add_option("--max-memory", options->maxMemory, "Refuse above this estimate (default: 75% of RAM), e.g. 2G");
  addCommonOptions(*sub, options->common);
  sub->callback([options, influences, &exitCode] {
    options->maxInfluencesGiven = influences->count() > 0;
    exitCode = runBind(*options);
  });
}

}  // namespace cagebake::cli
