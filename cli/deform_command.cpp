// cagebake deform WEIGHTS POSED_CAGE -o OUT
// cagebake deform WEIGHTS POSE1 [POSE2 ...] --cache OUT.pc2|OUT.mdd [--fps N]
#include <cmath>
#include <memory>

#include "cagebake/export/point_cache.h"
#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/posed_cage.h"
#include "cagebake/grids/weights_file.h"
#include "cagebake/runtime/deformer.h"
#include "cagebake/bake/control_handles.h"
#include "cli_support.h"

namespace cagebake::cli {
namespace {

struct DeformOptions {
  CommonOptions common;
  std::string weights, output, cache;
  std::vector<std::string> poses;
  std::vector<std::string> controls;  // posed control handles, one per pose (docs/handles.md)
  double fps = 24.0;
};

// The output names: exactly one of -o (one pose) and --cache (one or more).
void checkOutputs(const DeformOptions& o) {
  if (o.output.empty() == o.cache.empty())
    throw Error(ExitCode::Usage, "deform", "give either -o OUT (one posed cage) or --cache OUT.pc2|OUT.mdd (any number)");
  if (!o.output.empty() && o.poses.size() != 1)
    throw Error(ExitCode::Usage, "deform", "-o writes one deformed model; " + std::to_string(o.poses.size()) +
                                               " posed cages need --cache OUT.pc2|OUT.mdd");
  PointCacheFormat format;
  if (!o.cache.empty() && !pointCacheFormatOf(o.cache, format))
    throw Error(ExitCode::Usage, o.cache, "a point cache must end in .pc2 or .mdd");
}

// Deforms by one posed cage; DataError for a point that overflows.
std::vector<Vec3> deformOne(const CommonOptions& common, const BoundWeights& bound, const std::string& path,
                            const std::vector<Vec3>& posed) {
  if (bound.method == WeightMethod::Green) {
    // A collapsed posed face has no normal: its psi term drops out of x'.
    std::size_t collapsed = 0;
    for (const Triangle& t : bound.cageTriangles)
      if (squaredNorm(cross(posed[t[1]] - posed[t[0]], posed[t[2]] - posed[t[0]])) == 0.0) ++collapsed;
    if (collapsed)
      warn(common, path, std::to_string(collapsed) + " posed faces have zero area; their Green face terms vanish");
  }
  std::vector<Vec3> out;
  deformModel(bound, posed, out);
  // Finite weights and a finite posed cage can still overflow (coordinates near 1e308).
  for (std::size_t p = 0; p < out.size(); ++p)
    if (!isFinite(out[p]))
      throw Error(ExitCode::DataError, path,
                  "deformed point " + std::to_string(p) + " is not finite (posed cage coordinates too large?)");
  return out;
}

int runDeform(const DeformOptions& o) {
  const auto threads = limitThreads(o.common);
  Stopwatch clock;
  checkOutputs(o);
  if (isCsvPath(o.weights))
    throw Error(ExitCode::DataError, o.weights, "CSV weights are an export format and cannot be deformed",
                "bind to a binary weights file (any name not ending in .csv)");
  const std::string& target = o.cache.empty() ? o.output : o.cache;
  std::vector<std::string> inputs = {o.weights};
  inputs.insert(inputs.end(), o.poses.begin(), o.poses.end());
  inputs.insert(inputs.end(), o.controls.begin(), o.controls.end());
  checkOutputWritable(target, inputs);
  const BoundWeights bound = readWeightsFile(o.weights);
  if (cageFingerprint(bound.cageVertices, bound.cageTriangles) != bound.cageFingerprint)
    throw Error(ExitCode::DataError, o.weights, "the stored rest cage does not match its fingerprint");
  // Every pose is read and checked before anything is deformed or written.
  std::vector<std::vector<Vec3>> posed;
  if (!o.controls.empty() && o.controls.size() != o.poses.size())
    throw Error(ExitCode::Usage, "--controls", "give one posed handle file per posed cage (" + std::to_string(o.poses.size()) +
                                                   "), got " + std::to_string(o.controls.size()));
  for (std::size_t k = 0; k < o.poses.size(); ++k)
    posed.push_back(loadPosedCage(o.common, o.poses[k], bound,
                                  o.controls.empty() ? std::vector<Vec3>{} : loadControlHandles(o.controls[k]).vertices));

  Stopwatch deformClock;
  std::vector<std::vector<Vec3>> frames;
  for (std::size_t k = 0; k < posed.size(); ++k) frames.push_back(deformOne(o.common, bound, o.poses[k], posed[k]));
  const double deformSeconds = deformClock.seconds();
  if (o.cache.empty()) {
    PolygonMesh out;
    out.points = std::move(frames.front());
    out.faceOffsets = bound.model.faceOffsets;
    out.faceIndices = bound.model.faceIndices;
    writeMesh(o.output, out);
  } else {
    PointCacheFormat format;
    pointCacheFormatOf(o.cache, format);
    writeFileAtomically(o.cache, pointCacheBytes(format, frames, o.fps), "cannot write");
  }

  const std::size_t points = bound.model.points.size();
  say(o.common, "deformed " + std::to_string(points) + " points (" + methodName(bound.method) + ")" +
                    (o.cache.empty() ? "" : " by " + std::to_string(o.poses.size()) + " posed cages") + " -> " + target);
  nlohmann::json summary = {{"command", "deform"},
                            {"method", methodName(bound.method)},
                            {"weights", o.weights},
                            {"posed_cage", o.poses.front()},
                            {"output", target},
                            {"points", points},
                            {"seconds_deform", deformSeconds},
                            {"seconds_total", clock.seconds()}};
  if (!o.cache.empty()) {
    summary["posed_cages"] = o.poses;
    summary["cache_format"] = hasExtension(o.cache, "pc2") ? "pc2" : "mdd";
    summary["fps"] = o.fps;
  }
  printJson(o.common, summary);
  return 0;
}

}  // namespace

void registerDeform(CLI::App& app, int& exitCode) {
  auto options = std::make_shared<DeformOptions>();
  CLI::App* sub = app.add_subcommand("deform", "Deform a bound model by posed cages");
  sub->add_option("weights", options->weights, "Binary weights file from 'cagebake bind'")->required();
  sub->add_option("posed_cage", options->poses, "Posed cages: same topology as the rest cage (one for -o)")->required();
  sub->add_option("-o,--output", options->output, "Deformed model (mesh or .xyz), for one posed cage");
  sub->add_option("--cache", options->cache, "Point cache of every posed cage in order: .pc2 or .mdd (docs/formats.md)");
  sub->add_option("--controls", options->controls,
                  "Posed control handles (the bake's handle file, moved), one per posed cage (docs/handles.md)");
  sub->add_option("--fps", options->fps, "Frames per second stored in an .mdd cache's times (default 24)")
      ->check(finiteNumber(1e-6));
  addCommonOptions(*sub, options->common);
  sub->callback([options, &exitCode] { exitCode = runDeform(*options); });
}

}  // namespace cagebake::cli
