// OpenMesh importer/exporter that bypass OpenMesh's half-edge mesh.
//
// RawImporter records vertices and faces exactly as a reader reports them (vertex order,
// polygon faces, even faces a half-edge mesh would reject as non-manifold), so that our own
// cage checks see what the file says. RawExporter feeds a PolygonMesh to OpenMesh's writers.
#pragma once

#include <OpenMesh/Core/IO/exporter/BaseExporter.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>

#include "cagebake/grids/mesh.h"

namespace cagebake::detail {

class RawImporter : public OpenMesh::IO::BaseImporter {
 public:
  using VH = OpenMesh::VertexHandle;
  using FH = OpenMesh::FaceHandle;
  using HH = OpenMesh::HalfedgeHandle;
  using EH = OpenMesh::EdgeHandle;
  using Status = OpenMesh::Attributes::StatusInfo;

  PolygonMesh mesh;
  std::size_t badFace = SIZE_MAX;        // first face with an index outside the vertex list
  long badIndex = 0;
  std::size_t shortFace = SIZE_MAX;      // first face with fewer than 3 vertices

  VH add_vertex(const OpenMesh::Vec3f& p) override { return add_vertex(OpenMesh::Vec3d(p)); }
  VH add_vertex(const OpenMesh::Vec3d& p) override {
    mesh.points.push_back({p[0], p[1], p[2]});
    return VH(static_cast<int>(mesh.points.size() - 1));
  }
  VH add_vertex() override { return add_vertex(OpenMesh::Vec3d(0, 0, 0)); }
  HH add_edge(VH, VH) override { return HH(); }
  FH add_face(const VHandles& vs) override {
    const std::size_t face = mesh.faceCount();
    if (vs.size() < 3 && shortFace == SIZE_MAX) shortFace = face;
    for (const VH& v : vs) {
      if ((v.idx() < 0 || static_cast<std::size_t>(v.idx()) >= mesh.points.size()) && badFace == SIZE_MAX) {
        badFace = face;
        badIndex = v.idx();
      }
      mesh.faceIndices.push_back(static_cast<std::uint32_t>(std::max(v.idx(), 0)));
    }
    mesh.faceOffsets.push_back(static_cast<std::uint32_t>(mesh.faceIndices.size()));
    return FH(static_cast<int>(face));
  }
  FH add_face(HH) override { return FH(); }
  void add_face_texcoords(FH, VH, const std::vector<OpenMesh::Vec2f>&) override {}
  void add_face_texcoords(FH, VH, const std::vector<OpenMesh::Vec3f>&) override {}
  void set_face_texindex(FH, int) override {}
  void set_point(VH v, const OpenMesh::Vec3f& p) override {
    if (v.idx() >= 0 && static_cast<std::size_t>(v.idx()) < mesh.points.size()) mesh.points[v.idx()] = {p[0], p[1], p[2]};
  }
  void set_halfedge(VH, HH) override {}
  void set_normal(VH, const OpenMesh::Vec3f&) override {}
  void set_normal(VH, const OpenMesh::Vec3d&) override {}
  void set_color(VH, const OpenMesh::Vec3uc&) override {}
  void set_color(VH, const OpenMesh::Vec4uc&) override {}
  void set_color(VH, const OpenMesh::Vec3f&) override {}
  void set_color(VH, const OpenMesh::Vec4f&) override {}
  void set_texcoord(VH, const OpenMesh::Vec2f&) override {}
  void set_status(VH, const Status&) override {}
  void set_next(HH, HH) override {}
  void set_face(HH, FH) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(HH, const OpenMesh::Vec2f&) override {}
  void set_texcoord(VH, const OpenMesh::Vec3f&) override {}
  void set_texcoord(HH, const OpenMesh::Vec3f&) override {}
  void set_status(HH, const Status&) override {}
  void set_color(EH, const OpenMesh::Vec3uc&) override {}
  void set_color(EH, const OpenMesh::Vec4uc&) override {}
  void set_color(EH, const OpenMesh::Vec3f&) override {}
  void set_color(EH, const OpenMesh::Vec4f&) override {}
  void set_status(EH, const Status&) override {}
  void set_normal(FH, const OpenMesh::Vec3f&) override {}
  void set_normal(FH, const OpenMesh::Vec3d&) override {}
  void set_color(FH, const OpenMesh::Vec3uc&) override {}
  void set_color(FH, const OpenMesh::Vec4uc&) override {}
  void set_color(FH, const OpenMesh::Vec3f&) override {}
  void set_color(FH, const OpenMesh::Vec4f&) override {}
  void set_status(FH, const Status&) override {}
  void add_texture_information(int, std::string) override {}
  std::size_t n_vertices() const override { return mesh.points.size(); }
  std::size_t n_faces() const override { return mesh.faceCount(); }
  std::size_t n_edges() const override { return 0; }
};

class RawExporter : public OpenMesh::IO::BaseExporter {
 public:
  using VH = OpenMesh::VertexHandle;
  using FH = OpenMesh::FaceHandle;
  using HH = OpenMesh::HalfedgeHandle;
  using EH = OpenMesh::EdgeHandle;
  using Status = OpenMesh::Attributes::StatusInfo;

  explicit RawExporter(const PolygonMesh& m) : mesh_(m) {}

  OpenMesh::Vec3f point(VH v) const override { return OpenMesh::Vec3f(pointd(v)); }
  OpenMesh::Vec3d pointd(VH v) const override {
    const Vec3& p = mesh_.points[v.idx()];
    return {p.x, p.y, p.z};
  }
  bool is_point_double() const override { return true; }
  OpenMesh::Vec3f normal(VH) const override { return {0, 0, 0}; }
  OpenMesh::Vec3d normald(VH) const override { return {0, 0, 0}; }
  bool is_normal_double() const override { return true; }
  OpenMesh::Vec3uc color(VH) const override { return {0, 0, 0}; }
  OpenMesh::Vec4uc colorA(VH) const override { return {0, 0, 0, 0}; }
  OpenMesh::Vec3ui colori(VH) const override { return {0, 0, 0}; }
  OpenMesh::Vec4ui colorAi(VH) const override { return {0, 0, 0, 0}; }
  OpenMesh::Vec3f colorf(VH) const override { return {0, 0, 0}; }
  OpenMesh::Vec4f colorAf(VH) const override { return {0, 0, 0, 0}; }
  OpenMesh::Vec2f texcoord(VH) const override { return {0, 0}; }
  OpenMesh::Vec2f texcoord(HH) const override { return {0, 0}; }
  Status status(VH) const override { return {}; }
  unsigned int get_vhandles(FH f, std::vector<VH>& out) const override {
    out.clear();
    for (std::uint32_t k = mesh_.faceOffsets[f.idx()]; k < mesh_.faceOffsets[f.idx() + 1]; ++k)
      out.emplace_back(static_cast<int>(mesh_.faceIndices[k]));
    return static_cast<unsigned int>(out.size());
  }
  HH getHeh(FH, VH) const override { return HH(); }
  unsigned int get_face_texcoords(std::vector<OpenMesh::Vec2f>&) const override { return 0; }
  OpenMesh::Vec3f normal(FH) const override { return {0, 0, 0}; }
  OpenMesh::Vec3d normald(FH) const override { return {0, 0, 0}; }
  OpenMesh::Vec3uc color(FH) const override { return {0, 0, 0}; }
  OpenMesh::Vec4uc colorA(FH) const override { return {0, 0, 0, 0}; }
  OpenMesh::Vec3ui colori(FH) const override { return {0, 0, 0}; }
  OpenMesh::Vec4ui colorAi(FH) const override { return {0, 0, 0, 0}; }
  OpenMesh::Vec3f colorf(FH) const override { return {0, 0, 0}; }
  OpenMesh::Vec4f colorAf(FH) const override { return {0, 0, 0, 0}; }
  Status status(FH) const override { return {}; }
  OpenMesh::Vec3uc color(EH) const override { return {0, 0, 0}; }
  OpenMesh::Vec4uc colorA(EH) const override { return {0, 0, 0, 0}; }
  OpenMesh::Vec3ui colori(EH) const override { return {0, 0, 0}; }
  OpenMesh::Vec4ui colorAi(EH) const override { return {0, 0, 0, 0}; }
  OpenMesh::Vec3f colorf(EH) const override { return {0, 0, 0}; }
  OpenMesh::Vec4f colorAf(EH) const override { return {0, 0, 0, 0}; }
  Status status(EH) const override { return {}; }
  int get_halfedge_id(VH) override { return -1; }
  int get_halfedge_id(FH) override { return -1; }
  int get_next_halfedge_id(HH) override { return -1; }
  int get_to_vertex_id(HH) override { return -1; }
  int get_face_id(HH) override { return -1; }
  Status status(HH) const override { return {}; }
  std::size_t n_vertices() const override { return mesh_.points.size(); }
  std::size_t n_faces() const override { return mesh_.faceCount(); }
  std::size_t n_edges() const override { return 0; }
  bool is_triangle_mesh() const override {
    for (std::size_t f = 0; f < mesh_.faceCount(); ++f)
      if (mesh_.faceSize(f) != 3) return false;
    return true;
  }

 private:
  const PolygonMesh& mesh_;
};

}  // namespace cagebake::detail
