// cagebake info FILE: what a cage, model, weights file or harmonic bake holds.
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>

#include "cagebake/bake/control_handles.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/weights_file.h"
#include "cagebake/runtime/harmonic_bake_file.h"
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

// A harmonic bake: its metadata and grids, without loading the voxels.
nlohmann::json describeBake(const std::string& path) {
  const BakeFileSummary b = describeBakeFile(path);
  const BakeMetadata& m = b.metadata;
  nlohmann::json grids = nlohmann::json::array();
  std::int64_t weightVoxels = 0;
  std::int64_t sdfVoxels = -1;
  for (const auto& g : b.grids) {
    if (g.name == "cage.sdf") sdfVoxels = g.activeVoxels;
    else if (g.name.rfind("leaves_level_", 0) == 0) continue;  // version 2: leaf-cell masks, not weights
    else if (g.activeVoxels > 0) weightVoxels += g.activeVoxels;
  }
  nlohmann::json solver = nlohmann::json::parse(m.statsJson, nullptr, false);
  nlohmann::json j = {{"kind", "bake"},
                      {"format", kBakeFormatName},
                      {"format_version", m.formatVersion},
                      {"tool_version", m.toolVersion},
                      {"method", m.method},
                      {"cage_vertices", m.cageVertices.size()},
                      {"cage_triangles", m.cageTriangles.size()},
                      {"cage_fingerprint", m.cageFingerprint},
                      {"topology_fingerprint", topologyFingerprint(m.cageVertices.size(), m.cageTriangles)},
                      {"resolution", m.layout.resolution},
                      {"margin", m.layout.margin},
                      {"voxel_size", m.layout.voxelSize},
                      {"origin", {m.layout.origin.x, m.layout.origin.y, m.layout.origin.z}},
                      {"dims", {m.layout.dims[0], m.layout.dims[1], m.layout.dims[2]}},
                      {"tolerance", m.tolerance},
                      {"residual_target", m.residualTarget},
                      {"prune_tolerance", m.pruneTolerance},
                      {"max_residual", m.maxResidual},
                      {"max_iterations", m.maxIterations},
                      {"max_unity_error", m.maxUnityError},
                      {"max_linear_error", m.maxLinearError},
                      {"grids", b.grids.size()},
                      {"missing_weight_grids", b.missingWeightGrids},
                      {"has_signed_distance", b.hasSignedDistance},
                      {"weight_active_voxels", weightVoxels},
                      {"sdf_active_voxels", sdfVoxels}};
  if (m.formatVersion == kBakeFormatVersionAdaptive) {
    // Per level: stored samples (level 0 with the exterior band) and leaf cells, and the
    // level's voxel size (2^k x voxel_size).
    nlohmann::json levels = nlohmann::json::array();
    for (int k = 0; k < m.levels; ++k)
      levels.push_back({{"level", k},
                        {"voxel_size", std::ldexp(m.layout.voxelSize, k)},
                        {"samples", m.levelSamples[std::size_t(k)]},
                        {"leaf_cells", m.levelLeaves[std::size_t(k)]}});
    j["levels"] = m.levels;
    j["level_samples"] = std::move(levels);
  }
  if (!solver.is_discarded()) j["solver"] = solver;
  if (!m.handlesJson.empty()) {  // docs/handles.md: control vertices V.. are handle vertices
    const ControlHandles h = decodeControlHandles(m.handlesJson, m.cageVertices, path);
    auto at = [&](std::uint32_t k) {
      const Vec3& p = h.vertices[k];
      return nlohmann::json{{"control_vertex", h.cageVertexCount + k}, {"position", {p.x, p.y, p.z}}};
    };
    nlohmann::json points = nlohmann::json::array(), lines = nlohmann::json::array();
    for (std::uint32_t k : h.points) points.push_back(at(k));
    for (const auto& l : h.polylines) {
      nlohmann::json line = nlohmann::json::array();
      for (std::uint32_t k : l) line.push_back(at(k));
      lines.push_back(std::move(line));
    }
    j["handles"] = {{"cage_vertex_count", h.cageVertexCount}, {"handle_vertices", h.size()},
                    {"points", std::move(points)}, {"polylines", std::move(lines)}};
  }
  j["partial"] = m.partial;  // docs/farm.md: one cage-vertex range of a whole bake
  if (m.partial) {
    j["part_vertices"] = {m.partFirst, m.partLast};
    j["part_of"] = nlohmann::json::parse(m.partBake, nullptr, false);
    j["part_note"] = "a partial bake: merge it with the other parts (cagebake merge) before binding";
  }
  return j;
}

nlohmann::json describeMesh(const CommonOptions& common, const std::string& path) {
  const PolygonMesh mesh = readMeshAndWarn(common, path);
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
  nlohmann::json j = hasWeightsMagic(o.file)   ? describeWeights(o.file)
                     : hasOpenVdbMagic(o.file) ? describeBake(o.file)
                     : hasExtension(o.file, "vdb") ? describeBake(o.file)  // names the problem (not OpenVDB)
                     : hasExtension(o.file, "cbw") ? describeWeights(o.file)  // names the problem (bad magic, ...)
                                                   : describeMesh(o.common, o.file);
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
  CLI::App* sub = app.add_subcommand("info", "Describe a cage, model, weights file or harmonic bake");
  sub->add_option("file", options->file, "File to describe")->required();
  addCommonOptions(*sub, options->common);
  sub->callback([options, &exitCode] { exitCode = runInfo(*options); });
}

}  // namespace cagebake::cli
