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

// What readObj skipped with a warning (docs/formats.md "What the OBJ reader skips").
struct ObjSkipped {
  std::size_t count = 0;      // statements skipped
  std::size_t firstLine = 0;  // 1-based line of the first; 0 when none
  std::string firstText;      // that line, quoted (quoteLine)
};

// "skipped N statements cagebake does not use (the first on line L: '...')".
std::string describeSkipped(const ObjSkipped& skipped);

// Parses the contents of an .obj file (`path` names it in errors). `skipped`, when given,
// receives what was skipped with a warning.
//
// Accepted: 'v x y z [w]' (w ignored; also 'v x y z r g b' vertex colours, ignored), 'f' with
// 'i', 'i/t', 'i//n' and 'i/t/n' corners and negative (relative) indices, '#' comments,
// blank lines, '\' line continuations. Skipped silently: vt vn o g s mg usemtl mtllib usemap
// maplib l p lod bevel c_interp d_interp shadow_obj trace_obj ctech stech. Skipped and counted
// in `skipped`: any other statement on a line of text whose keyword is a word (a letter, then
// letters, digits, '_': the free-form geometry statements vp cstype deg curv parm end ...,
// unknown keywords), and lines of numbers only (an OFF-style "28388 56772 0" count line).
// Anything else (binary bytes, punctuation) is refused; a 'v' or 'f' that does not parse is
// refused, never skipped.
//
// Errors, all DataError (65), the first one in this order:
//   line N: cannot parse '<line>'   (the first line that is none of the above; when the
//                                     file has no vertex at all: "no vertices: not a mesh
//                                     (line N: cannot parse '<line>')")
//   no vertices: not a mesh [(skipped ...)]
//   face F has fewer than 3 vertices
//   face F references vertex K but there are only N vertices   (F, K 0-based; OBJ index 0
//                                     or a relative index before the first vertex gives K < 0)
PolygonMesh readObj(std::string_view text, const std::string& path, ObjSkipped* skipped = nullptr);

// 'v x y z' with 17 significant digits, then 'f a b c ...' with 1-based indices, faces
// verbatim (polygons kept).
void writeObj(std::ostream& out, const PolygonMesh& mesh);

}  // namespace cagebake::detail
