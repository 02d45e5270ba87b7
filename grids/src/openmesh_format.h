// The formats cagebake leaves to OpenMesh 9: reading .ply, .stl and .om, and writing .om.
//
// .ply and .stl are read through a raw importer (openmesh_adapters.h) that keeps the file's
// vertex order and faces verbatim; OpenMesh 9's PLY and STL readers hand positions over in
// single precision, so those coordinates are rounded to float (see mesh_io.cpp). .om, a
// half-edge format, is read into a real OpenMesh PolyMesh with double points (it keeps the
// precision the file was written with; cagebake writes doubles).
#pragma once

#include <ostream>
#include <string>

#include "cagebake/grids/mesh.h"

namespace cagebake::detail {

// Reads `path` (.ply, .stl or .om, by its extension `ext`). DataError (65): `not a readable
// .EXT mesh`, `no vertices: not a mesh`, `face F references vertex K but there are only N
// vertices`, `face F has fewer than 3 vertices`. The caller has checked that the file exists
// and is not empty.
PolygonMesh readWithOpenMesh(const std::string& path, const std::string& ext);

// Writes `mesh` as OpenMesh's binary .om (double-precision points) through a real OpenMesh
// PolyMesh. A half-edge mesh cannot hold every face list (non-manifold edges or vertices,
// a face that repeats a vertex): then CannotCreate (73, naming `path`) "this model cannot be
// stored as .om (non-manifold faces); use .obj, .off or .ply", before anything is written.
void writeOm(std::ostream& out, const PolygonMesh& mesh, const std::string& path);

}  // namespace cagebake::detail
