// STL: cagebake's own strict reader (binary and ASCII) and binary writer.
#pragma once

#include <ostream>
#include <string>
#include <string_view>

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

namespace cagebake::detail {

// STL input (binary or ASCII), strict: a binary file must be exactly 84 + 50 x count bytes,
// an ASCII file must be `solid ... (facet normal n n n outer loop vertex x y z x3 endloop
// endfacet)* endsolid`; every coordinate finite. Corners with equal coordinates become one
// vertex (first occurrence order), as STL has no shared vertices. DataError naming `path`.
PolygonMesh readStl(std::string_view data, const std::string& path);

}  // namespace cagebake::detail
