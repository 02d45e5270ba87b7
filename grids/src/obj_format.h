// Wavefront .obj: cagebake's own strict, double-precision reader and writer.
//
// Reading keeps exactly what the file says: every 'v' line is a vertex (in file order, at
// full double precision, non-finite values included so that readMesh can report them),
// every 'f' line is a face with its indices verbatim (repeated indices and faces with fewer
// than 3 vertices are kept and reported, never dropped). See readObj for the accepted
// syntax and the errors.
#pragma once

#include <ostream>
#include <string>
#include <string_view>

#include "cagebake/grids/mesh.h"

namespace cagebake::detail {

// Parses the contents of an .obj file (`path` names it in errors).
//
// Accepted: 'v x y z [w]' (w ignored; also 'v x y z r g b' vertex colours, ignored), 'f' with
// 'i', 'i/t', 'i//n' and 'i/t/n' corners and negative (relative) indices, '#' comments,
// blank lines, '\' line continuations; ignored: vt vn vp o g s mg usemtl mtllib usemap maplib
// l p lod bevel c_interp d_interp shadow_obj trace_obj ctech stech. Anything else is refused.
//
// Errors, all DataError (65), the first one in this order:
//   line N: cannot parse '<line>'   (the first line that is not one of the above; when the
//                                     file has no vertex at all: "no vertices: not a mesh
//                                     (line N: cannot parse '<line>')")
//   no vertices: not a mesh
//   face F has fewer than 3 vertices
//   face F references vertex K but there are only N vertices   (F, K 0-based; OBJ index 0
//                                     or a relative index before the first vertex gives K < 0)
PolygonMesh readObj(std::string_view text, const std::string& path);

// 'v x y z' with 17 significant digits, then 'f a b c ...' with 1-based indices, faces
// verbatim (polygons kept).
void writeObj(std::ostream& out, const PolygonMesh& mesh);

}  // namespace cagebake::detail
