#include "openmesh_format.h"

// OpenMesh's property containers default-construct VectorT<double, 3> (uninitialised by
// design) and GCC 12 flags that inside OpenMesh's own headers; not our code.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

// MeshIO.hh must come before the mesh types (OpenMesh's rule for registering the readers
// and writers).
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <algorithm>
#include <exception>
#include <fstream>
#include <locale>
#include <vector>

#include "cagebake/grids/error.h"
#include "openmesh_adapters.h"

namespace cagebake::detail {
namespace {

void quietOpenMesh() {
  // OpenMesh's readers and writers print their own complaints; ours are the one-line errors.
  static const bool once = [] {
    omerr().disable();
    omlog().disable();
    omout().disable();
    return true;
  }();
  (void)once;
}

// A PolyMesh with double-precision points, so that .om keeps full precision.
struct DoubleTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
};
using OmMesh = OpenMesh::PolyMesh_ArrayKernelT<DoubleTraits>;

// .om is a half-edge format: OpenMesh's OM reader rebuilds the connectivity from stored
// halfedges, which a raw importer cannot follow, so it is read into a real PolyMesh (with
// double points: .om files keep the precision they were written with). Such a file cannot
// hold a non-manifold face list anyway, so nothing is lost. Vertex order is the file's; each
// face starts at the vertex the file stores first.
PolygonMesh readOm(const std::string& path) {
  OmMesh om;
  OpenMesh::IO::Options options;
  bool ok = false;
  try {
    ok = OpenMesh::IO::read_mesh(om, path, options);
  } catch (const std::exception&) {
    ok = false;
  }
  if (!ok) throw Error(ExitCode::DataError, path, "not a readable .om mesh");
  PolygonMesh mesh;
  mesh.points.reserve(om.n_vertices());
  for (const auto v : om.vertices()) {
    const OmMesh::Point& p = om.point(v);
    mesh.points.push_back({p[0], p[1], p[2]});
  }
  for (const auto f : om.faces()) {
    for (const auto v : om.fv_range(f)) mesh.faceIndices.push_back(static_cast<std::uint32_t>(v.idx()));
    mesh.faceOffsets.push_back(static_cast<std::uint32_t>(mesh.faceIndices.size()));
  }
  return mesh;
}

}  // namespace

PolygonMesh readWithOpenMesh(const std::string& path, const std::string& ext) {
  quietOpenMesh();
  PolygonMesh mesh;
  if (ext == "om") {
    mesh = readOm(path);
  } else {
    RawImporter importer;
    OpenMesh::IO::Options options;
    bool ok = false;
    try {
      // From a stream in the classic locale: OpenMesh's ASCII PLY reader parses with
      // operator>>, which would follow a host process's global C++ locale ("0.5" misread
      // under a German one). Binary mode, as OpenMesh opens files itself.
      std::ifstream in(path, std::ios::in | std::ios::binary);
      in.imbue(std::locale::classic());
      ok = in && OpenMesh::IO::IOManager().read(in, ext, importer, options);
    } catch (const std::exception&) {
      ok = false;
    }
    if (!ok) throw Error(ExitCode::DataError, path, "not a readable ." + ext + " mesh");
    if (importer.badFace != SIZE_MAX && !importer.mesh.points.empty())
      throw Error(ExitCode::DataError, path,
                  "face " + std::to_string(importer.badFace) + " references vertex " +
                      std::to_string(importer.badIndex) + " but there are only " +
                      std::to_string(importer.mesh.points.size()) + " vertices");
    if (importer.shortFace != SIZE_MAX && !importer.mesh.points.empty())
      throw Error(ExitCode::DataError, path,
                  "face " + std::to_string(importer.shortFace) + " has fewer than 3 vertices");
    mesh = std::move(importer.mesh);
  }
  if (mesh.points.empty()) throw Error(ExitCode::DataError, path, "no vertices: not a mesh");
  return mesh;
}

void writeOm(std::ostream& out, const PolygonMesh& mesh, const std::string& path) {
  quietOpenMesh();
  const Error cannotStore(ExitCode::CannotCreate, path,
                          "this model cannot be stored as .om (non-manifold faces); use .obj, .off or .ply");
  OmMesh om;
  om.reserve(mesh.points.size(), mesh.faceIndices.size(), mesh.faceCount());
  for (const Vec3& p : mesh.points) om.add_vertex(OmMesh::Point(p.x, p.y, p.z));
  std::vector<OmMesh::VertexHandle> corners;
  for (std::size_t f = 0; f < mesh.faceCount(); ++f) {
    corners.clear();
    for (std::uint32_t k = mesh.faceOffsets[f]; k < mesh.faceOffsets[f + 1]; ++k)
      corners.emplace_back(static_cast<int>(mesh.faceIndices[k]));
    // A repeated vertex would make OpenMesh build a loop edge; refuse it like any other
    // face a half-edge mesh cannot hold.
    std::vector<OmMesh::VertexHandle> sorted = corners;
    std::sort(sorted.begin(), sorted.end());
    if (corners.size() < 3 || std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) throw cannotStore;
    if (!om.add_face(corners).is_valid()) throw cannotStore;
  }
  OpenMesh::IO::Options options(OpenMesh::IO::Options::Binary);
  bool ok = false;
  try {
    ok = OpenMesh::IO::write_mesh(om, out, "om", options);
  } catch (const std::exception&) {
    ok = false;
  }
  if (!ok) throw Error(ExitCode::CannotCreate, path, "write failed (OpenMesh could not write the .om file)");
}

}  // namespace cagebake::detail
