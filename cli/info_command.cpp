// cagebake info FILE: what a cage, model or weights file holds.
#include <cstring>
#include <fstream>
#include <memory>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/weights_file.h"
#include "cli_support.h"

namespace cagebake::cli {
namespace {

struct InfoOptions {
  CommonOptions common;
  std::string file;
};

bool hasWeightsMagic(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return in.gcount() == 8 && std::memcmp(magic, "CAGEBKWT", 8) == 0;
}

nlohmann::json describeWeights(const std::string& path) {
  const BoundWeights w = readWeightsFile(path);
  return {{"kind", "weights"},
          {"format_version", kWeightsFormatVersion},
          {"method", methodName(w.method)},
          {"cage_vertices", w.cageVertices.size()},
          {"cage_triangles", w.cageTriangles.size()},
          {"cage_fingerprint", w.cageFingerprint},
          {"points", w.model.points.size()},
          {"model_faces", w.model.faceCount()},
          {"vertex_weight_nonzeros", w.vertexWeights.nonZeros()},
          {"face_weight_nonzeros", w.faceWeights.nonZeros()}};
}

nlohmann::json describeMesh(const std::string& path) {
  const PolygonMesh mesh = readMesh(path);
  nlohmann::json j = {{"kind", mesh.faceCount() ? "mesh" : "points"},
                      {"vertices", mesh.points.size()},
                      {"faces", mesh.faceCount()},
                      {"polygons_with_more_than_3_vertices", mesh.hasPolygons()}};
  if (mesh.faceCount() == 0) return j;
  const TriangleMesh triangles = triangulate(mesh);
  j["triangles_after_triangulation"] = triangles.triangles.size();
  j["triangulation"] = "fan from each face's first vertex: (p0, pk, pk+1)";
  try {
    const Cage cage = makeCage(triangles, path, faceOfTriangles(mesh));
    j["valid_cage"] = true;
    j["cage_fingerprint"] = cageFingerprint(cage);
    j["topology_fingerprint"] = topologyFingerprint(cage.vertexCount(), cage.triangles);
    j["bounding_box_diagonal"] = cage.diagonal;
    j["cage_warnings"] = cageWarnings(cage);
  } catch (const Error& e) {
    j["valid_cage"] = false;
    j["cage_problem"] = e.what();
  }
  return j;
}

int runInfo(const InfoOptions& o) {
  nlohmann::json j = hasWeightsMagic(o.file) ? describeWeights(o.file) : describeMesh(o.file);
  j["file"] = o.file;
  if (o.common.json) {
    printJson(o.common, j);
  } else if (!o.common.quiet) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      std::cout << it.key() << ": " << (it->is_string() ? it->get<std::string>() : it->dump()) << "\n";
    }
  }
  return 0;
}

}  // namespace

void registerInfo(CLI::App& app, int& exitCode) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* sub = app.add_subcommand("info", "Describe a cage, model or weights file");
  sub->add_option("file", options->file, "File to describe")->required();
  addCommonOptions(*sub, options->common);
  sub->callback([options, &exitCode] { exitCode = runInfo(*options); });
}

}  // namespace cagebake::cli
