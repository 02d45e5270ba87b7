// Mesh and point-list files.
//
// Reads .obj .off .ply .stl .om through OpenMesh (a raw importer keeps the file's vertex
// order and faces verbatim, including faces OpenMesh's half-edge meshes cannot hold, so
// validation sees exactly what the file says), and .xyz point lists (one "x y z" per
// line, '#' starts a comment). Writes the same formats; writes are atomic.
//
// Errors: NoInput (66) when the file is missing or unreadable; DataError (65) when it is
// empty, not a mesh, has an unsupported extension, non-finite coordinates or faces that
// reference missing vertices; CannotCreate (73) when an output cannot be written.
#pragma once

#include <string>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/mesh.h"

namespace cagebake {

// Reads any supported mesh or point list. Point lists have no faces.
PolygonMesh readMesh(const std::string& path);

// Writes points and faces (faces ignored for .xyz) to `path` atomically.
void writeMesh(const std::string& path, const PolygonMesh& mesh);

// Reads a polygon mesh, triangulates it (mesh.h) and validates it as a cage (cage.h).
Cage loadCage(const std::string& path);

// True when the extension is one readMesh/writeMesh understand.
bool isMeshPath(const std::string& path);

}  // namespace cagebake
