// Stanford .ply output: cagebake's own ASCII PLY writer, in double precision.
// (.ply input goes through OpenMesh; see openmesh_format.h.)
#pragma once

#include <ostream>
#include <string>

#include "cagebake/grids/mesh.h"

namespace cagebake::detail {

// ASCII PLY 1.0: `element vertex` with `property double x`, `y`, `z` (17 significant
// digits), then `element face` with `property list uchar int vertex_indices` (faces
// verbatim, 0-based); `uint` list counts instead of `uchar` when a face has more than 255
// vertices.
void writePly(std::ostream& out, const PolygonMesh& mesh);

}  // namespace cagebake::detail

namespace cagebake::detail {

// Checks a .ply file before OpenMesh reads it (OpenMesh's reader neither notices a file shorter
// than its header claims nor a 'nan' in an ASCII vertex, and misreports both): the magic and
// header, element counts against the file size (binary) or its lines (ASCII), and finite x, y, z
// for every vertex (ASCII and little-endian binary with fixed-size vertex records). DataError
// naming `path`, e.g. "the header claims 10000000 faces but the file holds 1".
void checkPlyCounts(const std::string& path);

}  // namespace cagebake::detail
