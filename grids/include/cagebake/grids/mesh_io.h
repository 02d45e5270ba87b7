// Mesh and point-list files.
//
// Reads .obj and .off with cagebake's own strict, double-precision readers; .ply and .stl
// through OpenMesh (a raw importer keeps the file's vertex order and faces verbatim,
// including faces OpenMesh's half-edge meshes cannot hold; positions arrive as floats);
// .om through OpenMesh's half-edge mesh (double points); and .xyz point lists (exactly
// "x y z" per line, '#' starts a comment). Validation sees what the file says: no line is
// dropped, no face changed or re-ordered (only STL, which has no shared vertices, gets its
// equal corners merged by OpenMesh). Writes the same formats (.obj .off
// .ply .xyz in double precision, 17 significant digits; binary .stl in float32, polygons
// fan-triangulated; .om through OpenMesh); writes are atomic (atomic_file.h).
//
// Errors: NoInput (66) when the file is missing or unreadable; DataError (65) when it is
// empty, not a mesh, has an unsupported extension, a line that does not parse, non-finite
// coordinates or ones beyond +-1e30, implausible counts or faces that reference missing vertices; CannotCreate
// (73) when an output cannot be written (including a non-manifold model written as .om).
#pragma once

#include <string>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/mesh.h"

namespace cagebake {

// Every coordinate read must be finite and within +-kMaxCoordinate (docs/formats.md#reading):
// the supported range of positions, as CageTolerances bounds a cage's size.
constexpr double kMaxCoordinate = 1e30;

// Reads any supported mesh or point list. Point lists have no faces.
PolygonMesh readMesh(const std::string& path);

// Writes points and faces (faces ignored for .xyz) to `path` atomically.
void writeMesh(const std::string& path, const PolygonMesh& mesh);

// Reads a polygon mesh, triangulates it (mesh.h) and validates it as a cage (cage.h).
Cage loadCage(const std::string& path);

// True when the extension is one readMesh/writeMesh understand.
bool isMeshPath(const std::string& path);

}  // namespace cagebake
