// cagebake bind CAGE MODEL -o WEIGHTS --method mvc|green [--outside extend|error]
#include <cmath>
#include <memory>

#include "cagebake/bake/green.h"
#include "cagebake/bake/mean_value.h"
#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/weights_checks.h"
#include "cagebake/grids/weights_file.h"
#include "cli_support.h"

namespace cagebake::cli {
namespace {

struct BindOptions {
  CommonOptions common;
  std::string cage, model, output, method, outside, maxMemory;
};

// Dense rows while computing plus the sparse copy in the file image.
double estimateBytes(std::size_t points, std::size_t columns) {
  return double(points) * double(columns) * (8.0 + 8.0 + 4.0) * 1.1 + double(points) * 64.0;
}

// Every value is finite, or this is a bug: never write NaN weights.
void requireFinite(const std::vector<double>& values, std::size_t columns, const std::string& what,
                   const std::string& model) {
  for (std::size_t k = 0; k < values.size(); ++k)
    if (!std::isfinite(values[k]))
      throw Error(ExitCode::Internal, model,
                  "internal error: non-finite " + what + " at point " + std::to_string(k / columns) +
                      " (a bug: please report it with the cage and model)");
}

int runBind(const BindOptions& o) {
  const auto threads = limitThreads(o.common);
  Stopwatch clock;
  if (hasExtension(o.cage, "vdb"))
    throw Error(ExitCode::Usage, o.cage, "binding from a harmonic bake is not available in this version",
                "bind to a cage mesh with --method mvc or --method green");
  if (o.method.empty())
    throw Error(ExitCode::Usage, o.cage, "--method is required when binding to a cage mesh", "--method mvc|green");
  const bool green = o.method == "green";
  const std::string outside = o.outside.empty() ? (green ? "extend" : "") : o.outside;
  if (!green && !outside.empty())
    throw Error(ExitCode::Usage, "--outside",
                "mean value coordinates are defined everywhere and take no --outside policy");
  const std::uint64_t memoryLimit = o.maxMemory.empty() ? defaultMemoryLimit() : parseBytes(o.maxMemory, "--max-memory");
  checkOutputWritable(o.output, {o.cage, o.model});

  const Cage cage = loadCage(o.cage);
  for (const std::string& w : cageWarnings(cage)) warn(o.common, o.cage, w);
  PolygonMesh model = readMesh(o.model);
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
  sub->add_option("cage", options->cage, "Rest cage mesh (or a harmonic bake .vdb, later)")->required();
  sub->add_option("model", options->model, "Model mesh or .xyz point list")->required();
  sub->add_option("-o,--output", options->output, "Weights file (binary; .csv for dense text)")->required();
  sub->add_option("--method", options->method, "Closed-form coordinates: mvc or green")
      ->check(CLI::IsMember({"mvc", "green"}));
  sub->add_option("--outside", options->outside, "Green: points outside the cage: extend (default) or error")
      ->check(CLI::IsMember({"extend", "error"}));
  sub->add_option("--max-memory", options->maxMemory, "Refuse above this estimate (default: 75% of RAM), e.g. 2G");
  addCommonOptions(*sub, options->common);
  sub->callback([options, &exitCode] { exitCode = runBind(*options); });
}

}  // namespace cagebake::cli
