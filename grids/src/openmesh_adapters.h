// OpenMesh importer that bypasses OpenMesh's half-edge mesh (used for .ply, .stl, .om input).
//
// RawImporter records vertices and faces exactly as a reader reports them (vertex order,
// polygon faces, even faces a half-edge mesh would reject as non-manifold), so that our own
// cage checks see what the file says. (Output never goes through OpenMesh's exporter
// interface: .om is written from a real PolyMesh, see openmesh_format.cpp.)
#pragma once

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

}  // namespace cagebake::detail
