// cagebake deform WEIGHTS POSED_CAGE -o OUT
#include <cmath>
#include <memory>

#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/posed_cage.h"
#include "cagebake/grids/weights_file.h"
#include "cagebake/runtime/deformer.h"
#include "cli_support.h"

namespace cagebake::cli {
namespace {

struct DeformOptions {
  CommonOptions common;
  std::string weights, posed, output;
};

// The posed cage must have the rest cage's topology (same vertex count; when it has faces,
// the same oriented triangles, its polygons in any order and each starting at any of its
// vertices: posed_cage.h). A point list supplies positions only. Deformation uses the rest
// triangles with the posed positions, so a reordered posed cage deforms bitwise as the rest
// order does.
std::vector<Vec3> loadPosedCage(const CommonOptions& common, const std::string& path, const BoundWeights& bound) {
  const PolygonMesh posed = readMeshAndWarn(common, path);
  const std::size_t nv = bound.cageVertices.size();
  if (posed.points.size() != nv)
    throw Error(ExitCode::DataError, path,
                "posed cage has " + std::to_string(posed.points.size()) + " vertices, the rest cage has " +
                    std::to_string(nv),
                "pose the cage the weights were bound to");
  if (posed.faceCount() > 0) {
    if (!samePosedTopology(posed, nv, bound.cageTriangles))
      throw Error(ExitCode::DataError, path,
                  "posed cage topology differs from the rest cage (fingerprint " +
                      topologyFingerprint(nv, triangulate(posed).triangles) + ", expected " +
                      topologyFingerprint(nv, bound.cageTriangles) + ")",
                  "pose the cage the weights were bound to, moving vertices only (its polygons may be listed in "
                  "any order, each from any of its vertices)");
  }
  return posed.points;
}

int runDeform(const DeformOptions& o) {
  const auto threads = limitThreads(o.common);
  Stopwatch clock;
  if (isCsvPath(o.weights))
    throw Error(ExitCode::DataError, o.weights, "CSV weights are an export format and cannot be deformed",
                "bind to a binary weights file (any name not ending in .csv)");
  checkOutputWritable(o.output, {o.weights, o.posed});
  const BoundWeights bound = readWeightsFile(o.weights);
  if (cageFingerprint(bound.cageVertices, bound.cageTriangles) != bound.cageFingerprint)
    throw Error(ExitCode::DataError, o.weights, "the stored rest cage does not match its fingerprint");
  const std::vector<Vec3> posed = loadPosedCage(o.common, o.posed, bound);
  if (bound.method == WeightMethod::Green) {
    // A collapsed posed face has no normal: its psi term drops out of x'.
    std::size_t collapsed = 0;
    for (const Triangle& t : bound.cageTriangles)
      if (squaredNorm(cross(posed[t[1]] - posed[t[0]], posed[t[2]] - posed[t[0]])) == 0.0) ++collapsed;
    if (collapsed)
      warn(o.common, o.posed, std::to_string(collapsed) + " posed faces have zero area; their Green face terms vanish");
  }

  Stopwatch deformClock;
  PolygonMesh out;
  Deformer(bound).deform(posed, out.points);
  const double deformSeconds = deformClock.seconds();
  // Finite weights and a finite posed cage can still overflow (coordinates near 1e308).
  for (std::size_t p = 0; p < out.points.size(); ++p)
    if (!isFinite(out.points[p]))
      throw Error(ExitCode::DataError, o.posed,
                  "deformed point " + std::to_string(p) + " is not finite (posed cage coordinates too large?)");
  out.faceOffsets = bound.model.faceOffsets;
  out.faceIndices = bound.model.faceIndices;
  writeMesh(o.output, out);

  say(o.common, "deformed " + std::to_string(out.points.size()) + " points (" + methodName(bound.method) + ") -> " +
                    o.output);
  printJson(o.common, {{"command", "deform"},
                       {"method", methodName(bound.method)},
                       {"weights", o.weights},
                       {"posed_cage", o.posed},
                       {"output", o.output},
                       {"points", out.points.size()},
                       {"seconds_deform", deformSeconds},
                       {"seconds_total", clock.seconds()}});
  return 0;
}

}  // namespace

void registerDeform(CLI::App& app, int& exitCode) {
  auto options = std::make_shared<DeformOptions>();
  CLI::App* sub = app.add_subcommand("deform", "Deform a bound model by a posed cage");
  sub->add_option("weights", options->weights, "Binary weights file from 'cagebake bind'")->required();
  sub->add_option("posed_cage", options->posed, "Posed cage: same topology as the rest cage")->required();
  sub->add_option("-o,--output", options->output, "Deformed model (mesh or .xyz)")->required();
  addCommonOptions(*sub, options->common);
  sub->callback([options, &exitCode] { exitCode = runDeform(*options); });
}

}  // namespace cagebake::cli
