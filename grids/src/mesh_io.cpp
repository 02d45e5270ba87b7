#include "cagebake/grids/mesh_io.h"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "openmesh_adapters.h"

namespace cagebake {
namespace {

std::string extensionOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool isOpenMeshExtension(const std::string& ext) {
  return ext == "obj" || ext == "off" || ext == "ply" || ext == "stl" || ext == "om";
}

// Opens `path` for reading or throws NoInput with the system's reason.
std::ifstream openInput(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ExitCode::NoInput, path, std::string("cannot open: ") + std::strerror(errno));
  return in;
}

void quietOpenMesh() {
  // OpenMesh's readers print their own complaints; ours are the one-line errors.
  static const bool once = [] {
    omerr().disable();
    omlog().disable();
    omout().disable();
    return true;
  }();
  (void)once;
}

PolygonMesh readPointList(const std::string& path) {
  std::ifstream in = openInput(path);
  PolygonMesh mesh;
  std::string line;
  std::size_t lineNumber = 0;
  while (std::getline(in, line)) {
    ++lineNumber;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream fields(line);
    std::string x, y, z, extra;
    fields >> x >> y >> z;
    Vec3 p;
    try {
      std::size_t ix = 0, iy = 0, iz = 0;
      p = {std::stod(x, &ix), std::stod(y, &iy), std::stod(z, &iz)};
      if (ix != x.size() || iy != y.size() || iz != z.size()) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throw Error(ExitCode::DataError, path, "line " + std::to_string(lineNumber) + " is not an 'x y z' point");
    }
    mesh.points.push_back(p);
  }
  if (in.bad()) throw Error(ExitCode::NoInput, path, "read error");
  if (mesh.points.empty()) throw Error(ExitCode::DataError, path, "no points: empty point list");
  return mesh;
}

PolygonMesh readOpenMeshFile(const std::string& path) {
  {
    std::ifstream probe = openInput(path);
    if (probe.peek() == std::ifstream::traits_type::eof())
      throw Error(ExitCode::DataError, path, "empty file: not a mesh");
  }
  quietOpenMesh();
  detail::RawImporter importer;
  OpenMesh::IO::Options options;
  bool ok = false;
  try {
    ok = OpenMesh::IO::IOManager().read(path, importer, options);
  } catch (const std::exception& e) {
    ok = false;
  }
  if (!ok) throw Error(ExitCode::DataError, path, "not a readable ." + extensionOf(path) + " mesh");
  if (importer.mesh.points.empty()) throw Error(ExitCode::DataError, path, "no vertices: not a mesh");
  if (importer.badFace != SIZE_MAX)
    throw Error(ExitCode::DataError, path,
                "face " + std::to_string(importer.badFace) + " references vertex " + std::to_string(importer.badIndex) +
                    " but there are only " + std::to_string(importer.mesh.points.size()) + " vertices");
  if (importer.shortFace != SIZE_MAX)
    throw Error(ExitCode::DataError, path, "face " + std::to_string(importer.shortFace) + " has fewer than 3 vertices");
  return std::move(importer.mesh);
}

}  // namespace

bool isMeshPath(const std::string& path) {
  const std::string ext = extensionOf(path);
  return ext == "xyz" || isOpenMeshExtension(ext);
}

PolygonMesh readMesh(const std::string& path) {
  const std::string ext = extensionOf(path);
  if (!isMeshPath(path)) {
    openInput(path);  // a missing file is reported as missing, whatever its name
    throw Error(ExitCode::DataError, path, "unsupported extension '." + ext + "'",
                "meshes: .obj .off .ply .stl .om; point lists: .xyz");
  }
  PolygonMesh mesh = ext == "xyz" ? readPointList(path) : readOpenMeshFile(path);
  for (std::size_t i = 0; i < mesh.points.size(); ++i)
    if (!isFinite(mesh.points[i])) {
      std::ostringstream s;
      s << "vertex " << i << " has a non-finite coordinate (" << mesh.points[i].x << ", " << mesh.points[i].y << ", "
        << mesh.points[i].z << ")";
      throw Error(ExitCode::DataError, path, s.str());
    }
  return mesh;
}

void writeMesh(const std::string& path, const PolygonMesh& mesh) {
  const std::string ext = extensionOf(path);
  if (!isMeshPath(path))
    throw Error(ExitCode::CannotCreate, path, "unsupported output extension '." + ext + "'",
                "meshes: .obj .off .ply .stl .om; point lists: .xyz");
  checkOutputWritable(path);
  AtomicOutput output(path);
  {
    std::ofstream out(output.temporaryPath(), std::ios::binary);
    if (!out) throw Error(ExitCode::CannotCreate, path, std::string("cannot create: ") + std::strerror(errno));
    bool ok = true;
    if (ext == "xyz") {
      out.precision(17);
      for (const Vec3& p : mesh.points) out << p.x << ' ' << p.y << ' ' << p.z << '\n';
    } else {
      quietOpenMesh();
      detail::RawExporter exporter(mesh);
      OpenMesh::IO::Options options;
      if (ext == "om" || ext == "stl") options += OpenMesh::IO::Options::Binary;
      ok = OpenMesh::IO::IOManager().write(out, ext, exporter, options, 17);
    }
    out.flush();
    if (!ok || !out) throw Error(ExitCode::CannotCreate, path, "write failed (disk full or format error)");
  }
  output.commit();
}

Cage loadCage(const std::string& path) {
  const PolygonMesh polygons = readMesh(path);
  if (polygons.faceCount() == 0)
    throw Error(ExitCode::DataError, path, "no faces: a cage must be a closed triangle or polygon mesh");
  std::vector<std::uint32_t> faceOf;
  for (std::uint32_t f = 0; f < polygons.faceCount(); ++f)
    for (std::size_t k = 2; k < polygons.faceSize(f); ++k) faceOf.push_back(f);
  return makeCage(triangulate(polygons), path, faceOf);
}

}  // namespace cagebake
