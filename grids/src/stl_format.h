// STL output: cagebake's own binary STL writer. (.stl input goes through OpenMesh; see
// openmesh_format.h.)
#pragma once

#include <ostream>
#include <string>

#include "cagebake/grids/mesh.h"

namespace cagebake::detail {

// Binary STL: an 80-byte header (not starting with "solid"), the u32 triangle count, then per
// triangle the normal and three corners as float32 (STL is single precision by definition)
// and a zero u16 attribute; little-endian. Polygons are fan-triangulated exactly as
// triangulate() in mesh.h does; each normal is the unit normal of its triangle (zero for a
// degenerate one). STL has no shared vertices: readers merge equal corners. CannotCreate (73,
// naming `path`) when the mesh has more than 2^32 - 1 triangles.
void writeStl(std::ostream& out, const PolygonMesh& mesh, const std::string& path);

}  // namespace cagebake::detail
