// Cage: a validated, closed, 2-manifold, outward-oriented triangle mesh with the derived
// geometry every coordinate method needs (unit face normals, unique edges, pseudo-normals).
//
// makeCage() is the only way to build one; it runs every check in
// docs/cages.md and throws Error(ExitCode::DataError, file, ...) naming the first
// offending element by index (vertex, triangle or edge). Triangle indices in messages
// are those after fan triangulation (see mesh.h); the message also names the file face.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cagebake/grids/mesh.h"
#include "cagebake/grids/vec3.h"

namespace cagebake {

using Edge = std::array<std::uint32_t, 2>;  // vertex indices, first < second

struct Cage {
  std::vector<Vec3> vertices;        // #V rest positions
  std::vector<Triangle> triangles;   // #T counter-clockwise seen from outside
  std::vector<Vec3> normals;         // #T unit outward normals n = normalize((v1-v0) x (v2-v0))
  std::vector<double> areas;         // #T triangle areas
  std::vector<Edge> edges;           // #E unique undirected edges, sorted
  std::vector<std::array<std::uint32_t, 3>> triangleEdges;  // #T: edge of (t[k], t[k+1 mod 3])
  std::vector<std::array<std::int8_t, 3>> triangleEdgeSigns;  // +1 when t runs edges[e][0] -> [1]
  std::vector<Vec3> edgePseudoNormals;    // #E normalized sum of the two face normals
  std::vector<Vec3> vertexPseudoNormals;  // #V angle-weighted vertex normals (Baerentzen-Aanaes)
  Vec3 boundsMin, boundsMax;              // bounding box of the referenced vertices
  double diagonal = 0.0;                  // its diagonal: the length scale of every tolerance
  std::vector<std::uint32_t> unreferencedVertices;  // allowed, warned about

  std::size_t vertexCount() const { return vertices.size(); }
  std::size_t triangleCount() const { return triangles.size(); }
};

// Relative tolerances, multiplied by the cage's bounding-box diagonal (or its square).
struct CageTolerances {
  // A triangle is degenerate when twice its area is <= this times diagonal^2.
  static constexpr double degenerateArea = 1e-12;
  // The supported sizes: the bounding-box diagonal must lie in [minDiagonal, maxDiagonal]
  // (outside it the tolerances and the coordinates' products underflow or overflow).
  static constexpr double minDiagonal = 1e-30;
  static constexpr double maxDiagonal = 1e30;
};

// Validates `mesh` as a cage and derives its geometry. `file` is used in messages.
// `faceOfTriangle` (optional, #T) maps each triangle back to the file's face index.
Cage makeCage(TriangleMesh mesh, const std::string& file,
              const std::vector<std::uint32_t>& faceOfTriangle = {});

// A stable 64-bit fingerprint (16 hex digits) of topology and rest positions
// (FNV-1a over the little-endian bytes; see docs/formats.md).
std::string cageFingerprint(const std::vector<Vec3>& vertices, const std::vector<Triangle>& triangles);
inline std::string cageFingerprint(const Cage& cage) { return cageFingerprint(cage.vertices, cage.triangles); }
// The same over the topology only (#V, #T, triangle indices): a posed cage must match it.
std::string topologyFingerprint(std::size_t vertexCount, const std::vector<Triangle>& triangles);

// Warnings raised while building a cage (unreferenced vertices), one line each.
std::vector<std::string> cageWarnings(const Cage& cage);

}  // namespace cagebake
