// Mesh and point-list files: dispatch by extension, the .xyz format, and the checks every
// input gets.
//
// Who reads and writes what:
//   .obj  .off   our own strict readers and writers (obj_format.cpp, off_format.cpp), in
//                double precision. OpenMesh 9's OBJ and OFF readers parse coordinates as
//                32-bit floats (0.3 becomes 0.30000001192092896) and silently drop or
//                misread what they cannot parse: a 'v nan 0 0' line vanishes (shifting
//                every later vertex index), a face 'f 1 2 2' loses its repeated index and
//                then the whole face, non-finite OFF values derail the parse. Those are
//                exactly the defects cage validation must report, so these two formats,
//                the ones cages and models mostly come in, do not go through OpenMesh.
//   .ply         read by OpenMesh (openmesh_format.cpp) through a raw importer that keeps
//                vertex order and faces verbatim, after our own header check (element
//                counts against the file, finite vertices: ply_format.cpp), which OpenMesh
//                skips; OpenMesh 9 hands positions over as floats, so PLY input is rounded
//                to single precision (even with `property double`).
//   .stl         our own strict reader (stl_format.cpp), binary and ASCII, float32 by
//                definition; equal corners are merged into one vertex.
//   .om          read by OpenMesh into a real half-edge PolyMesh with double points (the OM
//                reader rebuilds stored halfedges, which a raw importer cannot follow); it
//                keeps the precision the file was written with, which is double for files
//                cagebake writes.
//   .ply         written by our ASCII writer (ply_format.cpp) with `property double`.
//   .stl         written by our binary writer (stl_format.cpp); float32 by definition.
//   .om          written by OpenMesh from a real PolyMesh (openmesh_format.cpp); refused
//                (73) when the faces do not form a manifold half-edge mesh.
//   .xyz         read and written here, double precision.
#include "cagebake/grids/mesh_io.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>

#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/input_file.h"
#include "cagebake/grids/number_text.h"
#include "obj_format.h"
#include "off_format.h"
#include "openmesh_format.h"
#include "ply_format.h"
#include "stl_format.h"
#include "text_scan.h"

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

bool isMeshExtension(const std::string& ext) {
  return ext == "obj" || ext == "off" || ext == "ply" || ext == "stl" || ext == "om";
}

// One "x y z" per line; '#' comments and blank lines skipped; nothing else on a line.
PolygonMesh readPointList(const std::string& path, std::string_view text) {
  PolygonMesh mesh;
  // One point per line at most: reserved once (untouched capacity stays virtual).
  detail::reserveLarge(mesh.points, std::size_t(std::count(text.begin(), text.end(), '\n')) + 1);
  detail::LineReader lines(text);
  std::string_view line;
  while (lines.next(line)) {
    detail::Tokens tokens(line, true);  // '#' starts a comment
    if (tokens.atEnd()) continue;
    double v[3];
    std::string_view token;
    bool ok = true;
    for (double& c : v) ok = ok && tokens.next(token) && detail::parseDouble(token, c);
    if (!ok || !tokens.atEnd())
      throw Error(ExitCode::DataError, path, "line " + std::to_string(lines.lineNumber()) + " is not an 'x y z' point");
    mesh.points.push_back({v[0], v[1], v[2]});
  }
  if (mesh.points.empty()) throw Error(ExitCode::DataError, path, "no points: empty point list");
  return mesh;
}

void writePointList(std::ostream& out, const PolygonMesh& mesh) {
  std::string chunk;
  for (const Vec3& p : mesh.points) {
    detail::appendPoint(chunk, p);
    detail::flushChunk(out, chunk);
  }
  detail::flushChunk(out, chunk, true);
}

}  // namespace

bool isMeshPath(const std::string& path) {
  const std::string ext = extensionOf(path);
  return ext == "xyz" || isMeshExtension(ext);
}

PolygonMesh readMesh(const std::string& path, MeshReadReport* report) {
  if (report) *report = MeshReadReport{};
  const std::string ext = extensionOf(path);
  if (!isMeshPath(path)) {
    checkInputFile(path);  // a missing file is reported as missing, whatever its name
    throw Error(ExitCode::DataError, path, ext.empty() ? std::string("no file extension to tell its format")
                                                       : "unsupported extension '." + ext + "'",
                "meshes: .obj .off .ply .stl .om; point lists: .xyz");
  }
  PolygonMesh mesh;
  if (ext == "xyz") {
    mesh = readPointList(path, detail::FileBytes(path).view());
  } else if (ext == "stl") {
    mesh = detail::readStl(detail::FileBytes(path).view(), path);
  } else if (ext == "obj" || ext == "off") {
    const detail::FileBytes file(path);
    const std::string_view text = file.view();
    if (text.empty()) throw Error(ExitCode::DataError, path, "empty file: not a mesh");
    std::string_view body = text;
    if (body.substr(0, 3) == "\xEF\xBB\xBF") body.remove_prefix(3);  // a UTF-8 byte order mark
    if (ext == "off") {
      mesh = detail::readOff(body, path);
    } else {
      detail::ObjSkipped skipped;
      mesh = detail::readObj(body, path, &skipped);
      if (report && skipped.count != 0) {
        report->skippedStatements = skipped.count;
        report->firstSkippedLine = skipped.firstLine;
        report->firstSkippedText = skipped.firstText;
        report->warnings.push_back(detail::describeSkipped(skipped));
      }
    }
  } else {
    checkInputFile(path);
    if (std::ifstream(path, std::ios::binary).peek() == std::ifstream::traits_type::eof())
      throw Error(ExitCode::DataError, path, "empty file: not a mesh");
    if (ext == "ply") detail::checkPlyCounts(path);
    mesh = detail::readWithOpenMesh(path, ext);
  }
  for (std::size_t i = 0; i < mesh.points.size(); ++i) {
    const Vec3& p = mesh.points[i];
    const bool finite = isFinite(p);
    if (!finite || std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) > kMaxCoordinate) {
      // Coordinates as an ostream's default (6 significant digits) wrote them, in the C locale.
      const std::string where = "(" + formatDouble(p.x, 6) + ", " + formatDouble(p.y, 6) + ", " + formatDouble(p.z, 6) + ")";
      throw Error(ExitCode::DataError, path,
                  "vertex " + std::to_string(i) +
                      (finite ? " has a coordinate outside the supported range [-1e30, 1e30] " : " has a non-finite coordinate ") +
                      where,
                  finite ? "rescale the mesh into that range" : "");
    }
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
    if (ext == "xyz") writePointList(out, mesh);
    else if (ext == "obj") detail::writeObj(out, mesh);
    else if (ext == "off") detail::writeOff(out, mesh);
    else if (ext == "ply") detail::writePly(out, mesh);
    else if (ext == "stl") detail::writeStl(out, mesh, path);
    else detail::writeOm(out, mesh, path);
    out.flush();
    out.close();
    if (!out) throw Error(ExitCode::CannotCreate, path, "write failed (disk full?)");
  }
  output.commit();
}

Cage loadCage(const std::string& path, MeshReadReport* report) {
  const PolygonMesh polygons = readMesh(path, report);
  if (polygons.faceCount() == 0)
    throw Error(ExitCode::DataError, path, "no faces: a cage must be a closed triangle or polygon mesh");
  return makeCage(triangulate(polygons), path, faceOfTriangles(polygons));
}

}  // namespace cagebake
