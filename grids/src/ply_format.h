// Stanford .ply output: cagebake's own ASCII PLY writer, in double precision.
// (.ply input goes through OpenMesh; see openmesh_format.h.)
#pragma once

#include <ostream>

#include "cagebake/grids/mesh.h"

namespace cagebake::detail {

// ASCII PLY 1.0: `element vertex` with `property double x`, `y`, `z` (17 significant
// digits), then `element face` with `property list uchar int vertex_indices` (faces
// verbatim, 0-based); `uint` list counts instead of `uchar` when a face has more than 255
// vertices.
void writePly(std::ostream& out, const PolygonMesh& mesh);

}  // namespace cagebake::detail
