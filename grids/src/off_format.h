// Object File Format (.off): cagebake's own strict, double-precision reader and writer.
//
// Reading keeps exactly what the file says: vertices in file order at full double
// precision (non-finite values included so that readMesh can report them), faces verbatim
// (repeated indices and faces with fewer than 3 vertices are kept and reported, never
// dropped). The counts in the header are checked against the file's size before anything
// is allocated. See readOff for the accepted syntax and the errors.
#pragma once

#include <ostream>
#include <string>
#include <string_view>

#include "cagebake/grids/mesh.h"

namespace cagebake::detail {

// Parses the contents of an .off file (`path` names it in errors).
//
// Accepted (ASCII only; '#' comments and blank lines anywhere):
//   OFF | COFF | NOFF | CNOFF          header line (the counts may follow on the same line)
//   nv nf ne                            counts (ne is ignored)
//   nv vertex lines                     x y z; NOFF adds nx ny nz; COFF adds 1 to 4 colour
//                                       values (CNOFF: after the normal); all ignored
//   nf face lines                       k i1 .. ik, then up to 4 colour values (ignored)
// Nothing but comments may follow the last face.
//
// Errors, all DataError (65):
//   not a readable .off mesh (...)       no OFF header
//   unsupported OFF variant 'X'         (ST, 4, n... headers)
//   binary OFF is not supported ...     ("OFF BINARY")
//   no vertices: not a mesh             (nv = 0)
//   header claims N vertices and F faces but the file is only B bytes
//                                       (checked before allocating: a vertex line takes at
//                                       least 6 bytes, a face line at least 2)
//   line N: cannot parse '<line>' (...) a counts, vertex or face line that does not parse,
//                                       or content after the last face
//   truncated: ...                      the file ends before nv vertices and nf faces
//   face F has fewer than 3 vertices
//   face F references vertex K but there are only N vertices   (F, K 0-based)
PolygonMesh readOff(std::string_view text, const std::string& path);

// "OFF", "nv nf 0", vertices with 17 significant digits, faces verbatim as "k i1 .. ik".
void writeOff(std::ostream& out, const PolygonMesh& mesh);

}  // namespace cagebake::detail
