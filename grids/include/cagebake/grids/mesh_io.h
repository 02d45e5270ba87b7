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
// empty, not a mesh, has an unsupported extension, a line that does not parse (an OBJ's unused statements are skipped: MeshReadReport), non-finite
// coordinates or ones beyond +-1e30, implausible counts or faces that reference missing vertices; CannotCreate
// (73) when an output cannot be written (including a non-manifold model written as .om).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/mesh.h"

namespace cagebake {

// Every coordinate read must be finite and within +-kMaxCoordinate (docs/formats.md#reading):
// the supported range of positions, as CageTolerances bounds a cage's size.
constexpr double kMaxCoordinate = 1e30;

// What a read skipped without refusing the file. Today only OBJ skips anything
// (docs/formats.md "What the OBJ reader skips"): statements cagebake does not use, counted,
// the first one named. `warnings` holds them as one-line messages without the file name
// (the CLI prints "cagebake: warning: <file>: <message>"); empty when nothing was skipped.
struct MeshReadReport {
  std::size_t skippedStatements = 0;  // OBJ statements skipped with a warning
  std::size_t firstSkippedLine = 0;   // 1-based line of the first one; 0 when none
  std::string firstSkippedText;       // that line, quoted as in messages
  std::vector<std::string> warnings;
};

// Reads any supported mesh or point list. Point lists have no faces. `report`, when given,
// is overwritten with what the read skipped. Numbers are read in the C locale's syntax
// whatever the process's locale (number_text.h); so are they written by writeMesh.
PolygonMesh readMesh(const std::string& path, MeshReadReport* report = nullptr);

// Writes points and faces (faces ignored for .xyz) to `path` atomically.
void writeMesh(const std::string& path, const PolygonMesh& mesh);

// Reads a polygon mesh, triangulates it (mesh.h) and validates it as a cage (cage.h);
// `report` as for readMesh.
Cage loadCage(const std::string& path, MeshReadReport* report = nullptr);

// True when the extension is one readMesh/writeMesh understand.
bool isMeshPath(const std::string& path);

}  // namespace cagebake
