// cagebake export WEIGHTS MODEL_MESH -o out.glb|out.gltf [--max-influences K] [--weights-format F]
//                 [--poses P1 P2 ...] [--controls H1 H2 ...] [--fps N]
// A bound model as a glTF 2.0 skin: one translation joint per cage vertex (docs/export.md).
#include <algorithm>
#include <cmath>
#include <memory>

#include "cagebake/bake/control_handles.h"
#include "cagebake/export/gltf_skin.h"
#include "cagebake/export/skin_influences.h"
#include "cagebake/export/truncation_cost.h"
#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/number_text.h"
#include "cagebake/grids/weights_file.h"
#include "cagebake/runtime/influence_limit.h"
#include "cli_support.h"

namespace cagebake::cli {
namespace {

// Weights in [-kNegativeTolerance, 0) are float noise (a bake stores weights >= -1e-7) and are
// set to 0; below it a skin cannot represent the row.
constexpr double kNegativeTolerance = 1e-6;
// The model mesh's points must be the bound ones to this fraction of the cage's diagonal.
constexpr double kModelTolerance = 1e-6;
constexpr int kMaxExportInfluences = 64;
constexpr const char* kCacheHint = "write a point cache instead: cagebake deform WEIGHTS POSE... --cache out.pc2";

struct ExportOptions {
  CommonOptions common;
  std::string weights, model, output, format = "float", choice = "auto";
  std::vector<std::string> poses;
  std::vector<std::string> controls;  // posed control handles, one per pose (docs/handles.md)
  int maxInfluences = 4;
  double fps = 24.0;
};

SkinWeightFormat parseFormat(const std::string& f) {
  return f == "unorm8" ? SkinWeightFormat::Unorm8 : f == "unorm16" ? SkinWeightFormat::Unorm16 : SkinWeightFormat::Float;
}

// Refuses what a skin cannot represent; clamps the float noise below 0 (the row renormalised).
// Returns how many rows were clamped.
std::size_t requireSkinnable(const std::string& name, BoundWeights& bound) {
  if (bound.method == WeightMethod::Green)
    throw Error(ExitCode::DataError, name,
                "Green coordinates cannot be exported as a skin (their face terms follow the posed cage's normals)",
                kCacheHint);
  SparseRows& w = bound.vertexWeights;
  std::size_t below = 0, clamped = 0, first = 0;
  double lowest = 0.0;
  for (std::size_t p = 0; p < w.rows(); ++p) {
    bool negative = false, refused = false;
    for (auto e = w.offsets[p]; e < w.offsets[p + 1]; ++e) {
      negative = negative || w.values[e] < 0.0;
      refused = refused || w.values[e] < -kNegativeTolerance;
      lowest = std::min(lowest, w.values[e]);
    }
    if (refused && below++ == 0) first = p;
    if (!negative || refused) continue;
    double sum = 0.0;
    for (auto e = w.offsets[p]; e < w.offsets[p + 1]; ++e) sum += (w.values[e] = std::max(0.0, w.values[e]));
    for (auto e = w.offsets[p]; e < w.offsets[p + 1]; ++e) w.values[e] /= sum;
    ++clamped;
  }
  if (below)
    throw Error(ExitCode::DataError, name,
                std::to_string(below) + " model points (the first: " + std::to_string(first) + ") have " +
                    methodName(bound.method) + " weights below -" + formatDouble(kNegativeTolerance, 3) + " (lowest " +
                    formatDouble(lowest, 4) + "), which a skin cannot represent",
                kCacheHint);
  return clamped;
}

// The model mesh: the bound model's points (to kModelTolerance x diagonal), its own faces.
PolygonMesh loadModel(const CommonOptions& common, const std::string& path, const BoundWeights& bound) {
  PolygonMesh model = readMeshAndWarn(common, path);
  const std::size_t P = bound.model.points.size();
  if (model.points.size() != P)
    throw Error(ExitCode::DataError, path,
                "model has " + std::to_string(model.points.size()) + " vertices, the weights were bound to " +
                    std::to_string(P),
                "export the model the weights were bound to");
  const double limit = kModelTolerance * referencedBounds(bound.cageVertices, bound.cageTriangles).diagonal();
  for (std::size_t p = 0; p < P; ++p)
    if (!(norm(model.points[p] - bound.model.points[p]) <= limit))
      throw Error(ExitCode::DataError, path,
                  "model vertex " + std::to_string(p) + " is not where the weights were bound (moved by " +
                      formatDouble(norm(model.points[p] - bound.model.points[p]), 6) + ")",
                  "export the model the weights were bound to, or bind the edited model again");
  for (std::uint32_t v : model.faceIndices)
    if (v >= P) throw Error(ExitCode::DataError, path, "a face names vertex " + std::to_string(v) + ", beyond the model");
  return model;
}

int runExport(const ExportOptions& o) {
  const auto threads = limitThreads(o.common);
  Stopwatch clock;
  const bool binary = hasExtension(o.output, "glb");
  if (!binary && !hasExtension(o.output, "gltf"))
    throw Error(ExitCode::Usage, o.output, "the output must end in .glb or .gltf");
  if (o.maxInfluences < 1 || o.maxInfluences > kMaxExportInfluences)
    throw Error(ExitCode::Usage, "--max-influences",
                "must be in 1.." + std::to_string(kMaxExportInfluences) + ", got " + std::to_string(o.maxInfluences));
  std::vector<std::string> inputs = {o.weights, o.model};
  inputs.insert(inputs.end(), o.poses.begin(), o.poses.end());
  inputs.insert(inputs.end(), o.controls.begin(), o.controls.end());
  checkOutputWritable(o.output, inputs);
  if (!o.controls.empty() && o.controls.size() != o.poses.size())
    throw Error(ExitCode::Usage, "--controls", "give one posed handle file per posed cage (" + std::to_string(o.poses.size()) +
                                                   "), got " + std::to_string(o.controls.size()));
  if (isCsvPath(o.weights))
    throw Error(ExitCode::DataError, o.weights, "CSV weights are an export format and cannot be exported again",
                "bind to a binary weights file (any name not ending in .csv)");
  BoundWeights bound = readWeightsFile(o.weights);
  if (cageFingerprint(bound.cageVertices, bound.cageTriangles) != bound.cageFingerprint)
    throw Error(ExitCode::DataError, o.weights, "the stored rest cage does not match its fingerprint");
  const std::size_t clamped = requireSkinnable(o.weights, bound);
  if (bound.cageVertices.size() > 65536)
    throw Error(ExitCode::DataError, o.weights, "a glTF skin holds at most 65536 joints, the cage has " +
                                                    std::to_string(bound.cageVertices.size()) + " vertices");
  const PolygonMesh model = loadModel(o.common, o.model, bound);
  std::vector<std::vector<Vec3>> poses;
  for (std::size_t k = 0; k < o.poses.size(); ++k)  // with handles: the posed handles after the cage (as deform)
    poses.push_back(loadPosedCage(o.common, o.poses[k], bound,
                                  o.controls.empty() ? std::vector<Vec3>{} : loadControlHandles(o.controls[k]).vertices));

  // Both limits, and what each costs (limited and quantised, as written) over the given poses or
  // the documented test pose; auto keeps the one with the smaller max error there.
  const std::vector<std::vector<Vec3>> costPoses =
      poses.empty() ? std::vector<std::vector<Vec3>>{truncationTestPose(bound.cageVertices, bound.cageTriangles)} : poses;
  Stopwatch limitClock;
  const SkinWeightFormat format = parseFormat(o.format);
  const SparseRows fitRows = limitInfluences(bound, o.maxInfluences, InfluenceChoice::Fit);
  const SparseRows topRows = limitInfluences(bound, o.maxInfluences, InfluenceChoice::Largest);
  const double limitSeconds = limitClock.seconds();
  Stopwatch costClock;
  const TruncationCost fitCost = truncationCost(bound, fitRows, costPoses);
  const TruncationCost largest = truncationCost(bound, topRows, costPoses);
  // auto: bind's rule (influence_limit.h: fit where the cage has >= 4K vertices, else largest),
  // so that the skin is `bind --max-influences K`'s. per-vertex: the limit with the smaller max
  // error over the poses (the error is linear in the pose, so between two keyframes it stays
  // below the larger of theirs).
  const std::string used = o.choice != "auto" ? o.choice
                                              : influenceChoiceName(resolveInfluenceChoice(
                                                    InfluenceChoice::Auto, bound.cageVertices.size(), o.maxInfluences));
  const SparseRows chosen = used == "fit"       ? fitRows
                            : used == "largest" ? topRows
                                                : pickRows(fitRows, pointTruncationErrors(bound, fitRows, costPoses),
                                                           topRows, pointTruncationErrors(bound, topRows, costPoses));
  const SkinInfluences influences = makeSkinInfluences(chosen, o.maxInfluences, format, o.weights);
  const TruncationCost cost = truncationCost(bound, influences.rows(), costPoses);
  const double costSeconds = costClock.seconds();
  std::size_t truncatedRows = 0;
  for (std::size_t p = 0; p < bound.vertexWeights.rows(); ++p)
    truncatedRows += bound.vertexWeights.offsets[p + 1] - bound.vertexWeights.offsets[p] > std::size_t(o.maxInfluences);

  GltfSkinScene scene;
  scene.model = &model;
  scene.restCage = &bound.cageVertices;
  scene.influences = &influences;
  scene.poses = std::move(poses);
  scene.fps = o.fps;
  scene.generator = std::string("cagebake ") + CAGEBAKE_VERSION;
  Stopwatch writeClock;
  writeFileAtomically(o.output, gltfSkinBytes(scene, binary), "cannot write");
  const double writeSeconds = writeClock.seconds();

  if (clamped) warn(o.common, o.weights, std::to_string(clamped) + " rows had weights in [-1e-6, 0): set to 0, renormalised");
  say(o.common, "exported " + std::to_string(model.points.size()) + " points, " + std::to_string(bound.cageVertices.size()) +
                    " joints, " + std::to_string(o.maxInfluences) + " influences (" + o.format + ", " + used +
                    ") -> " + o.output);
  say(o.common, "truncation cost over " + std::string(o.poses.empty() ? "the test pose" : "the given poses") +
                    " (x cage diagonal): written max " + formatDouble(cost.maxRelative, 3) + ", rms " +
                    formatDouble(cost.rmsRelative, 3) + "; fit max " + formatDouble(fitCost.maxRelative, 3) + ", rms " +
                    formatDouble(fitCost.rmsRelative, 3) + "; top-K renormalised max " + formatDouble(largest.maxRelative, 3) +
                    ", rms " + formatDouble(largest.rmsRelative, 3));
  printJson(o.common, {{"command", "export"},
                       {"method", methodName(bound.method)},
                       {"weights", o.weights},
                       {"model", o.model},
                       {"output", o.output},
                       {"format", binary ? "glb" : "gltf"},
                       {"points", model.points.size()},
                       {"joints", bound.cageVertices.size()},
                       {"max_influences", o.maxInfluences},
                       {"influence_sets", influences.sets},
                       {"weights_format", o.format},
                       {"influence_choice", o.choice},
                       {"influence_choice_used", used},
                       {"rows_truncated", truncatedRows},
                       {"rows_clamped", clamped},
                       {"poses", o.poses.size()},
                       {"fps", o.fps},
                       {"truncation",
                        {{"poses", o.poses.empty() ? "test" : "given"},
                         {"max_relative", cost.maxRelative},
                         {"rms_relative", cost.rmsRelative},
                         {"fit_max_relative", fitCost.maxRelative},
                         {"fit_rms_relative", fitCost.rmsRelative},
                         {"top_k_max_relative", largest.maxRelative},
                         {"top_k_rms_relative", largest.rmsRelative}}},
                       {"seconds_limit", limitSeconds},
                       {"seconds_cost", costSeconds},
                       {"seconds_write", writeSeconds},
                       {"seconds_total", clock.seconds()}});
  return 0;
}

}  // namespace

void registerExport(CLI::App& app, int& exitCode) {
  auto options = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand("export", "Export a bound model as a glTF 2.0 skin (.glb or .gltf)");
  sub->add_option("weights", options->weights, "Binary weights file (harmonic or mean value) from 'cagebake bind'")->required();
  sub->add_option("model", options->model, "The model mesh the weights were bound to (its faces are exported)")->required();
  sub->add_option("-o,--output", options->output, "glTF file: .glb (binary) or .gltf (JSON, buffer inline)")->required();
  sub->add_option("--max-influences", options->maxInfluences, "Joints per vertex, in sets of 4 (default 4; 1..64)");
  sub->add_option("--weights-format", options->format, "float (default), unorm8 or unorm16")
      ->check(CLI::IsMember({"float", "unorm8", "unorm16"}));
  sub->add_option("--influence-choice", options->choice,
                  "Which K weights: auto (default, as bind --max-influences: fit where the cage has >= 4K vertices, "
                  "else largest), fit (the K largest refitted), largest (top-K renormalised) or per-vertex (per vertex "
                  "the one with the smaller max error over the poses, or the test pose)")
      ->check(CLI::IsMember({"auto", "fit", "largest", "per-vertex"}));
  sub->add_option("--poses", options->poses, "Posed cages: one animation keyframe each");
  sub->add_option("--controls", options->controls,
                  "Posed control handles (the bake's handle file, moved), one per posed cage: their joints' keyframes "
                  "(docs/handles.md)");
  sub->add_option("--fps", options->fps, "Keyframes per second of the animation (default 24)")->check(finiteNumber(1e-6));
  addCommonOptions(*sub, options->common);
  sub->callback([options, &exitCode] { exitCode = runExport(*options); });
}

}  // namespace cagebake::cli
