// Interior control handles of a harmonic bake (docs/handles.md; Joshi et al. 2007): points and
// polylines inside the cage that act as extra Dirichlet boundaries, each handle vertex with a
// weight grid of its own, hat functions along the polylines.
//
// Control vertices. A bake with handles has V + H weight grids: the cage's V vertices, then the
// H handle vertices (the points in file order, then each polyline's vertices in order). The
// bake's rest "cage" (metadata cage_vertices, the weights file's cage) is the control cage:
// the cage's vertices followed by the handle vertices, which no triangle references. So every
// tool that reads a bake or a weights file (bind, deform, verify, Python) sees V + H weights,
// and x' = x + sum_i w_i (c'_i - c_i) deforms by the cage and the handles at once.
//
// Handle file (JSON, docs/formats.md "Handles"):
//   {"points": [[x, y, z], ...], "polylines": [[[x, y, z], [x, y, z], ...], ...]}
// Either key may be missing; a polyline needs >= 2 vertices; at least one handle vertex.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cagebake/bake/cage_voxelizer.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/vec3.h"

namespace cagebake {

struct ControlHandles {
  std::vector<Vec3> vertices;                         // H handle vertices
  std::vector<std::uint32_t> points;                  // indices into vertices: the point handles
  std::vector<std::vector<std::uint32_t>> polylines;  // indices into vertices, >= 2 each
  std::size_t cageVertexCount = 0;                    // V: handle vertex k is control vertex V + k
  double minValue = 0.0;                              // decoded metadata only: "min_value"

  std::size_t size() const { return vertices.size(); }
};

// Reads a handle file. Error(NoInput, path) when it cannot be read; Error(DataError, path)
// when it is not such JSON, a coordinate is not finite, a polyline has < 2 vertices or two
// equal consecutive vertices, or there is no handle vertex. cageVertexCount is left 0.
ControlHandles loadControlHandles(const std::string& path);

// The handles as the bake's cagebake.handles metadata (canonical JSON, no positions: those are
// the control cage's vertices V..V+H-1): {"cage_vertex_count": V, "points": [V + k, ...],
// "polylines": [[V + k, ...], ...], "min_value": m}, m the smallest entry of the handle samples'
// value rows (<= 0): by the discrete maximum principle no interior weight is below it (verify's
// min_weight bound for such bakes). And back, checked against the control cage's vertex count
// (Error(DataError, path) when inconsistent); the positions are filled from controlVertices.
std::string encodeControlHandles(const ControlHandles& handles, double minValue);
// What a partial bake's identity records of the handles (partial_bake.h): which control vertices
// are points and polylines (their positions are in the control cage's fingerprint), as the
// metadata JSON without min_value.
std::string controlHandlesIdentity(const ControlHandles& handles);
ControlHandles decodeControlHandles(const std::string& json, const std::vector<Vec3>& controlVertices,
                                    const std::string& path);

// Checks that every handle lies inside the cage, crosses no triangle and keeps at least
// minVoxels x voxelSize from the surface (distances sampled every voxelSize / 8 along each
// segment, so a handle may come up to voxelSize / 16 closer than measured). Throws
// Error(DataError, handlesPath, ...) naming the first handle that fails.
void checkControlHandles(const Cage& cage, const ControlHandles& handles, double voxelSize, const std::string& handlesPath,
                         double minVoxels = 2.0);

// The control cage: `cage` with the handle vertices appended (unreferenced). Sets
// handles.cageVertexCount. Throws what makeCage throws (cannot for a valid cage and finite handles).
Cage makeControlCage(const Cage& cage, ControlHandles& handles);

// What a bake with handles starts from: the handle file read (loadControlHandles), checked
// against the cage at the bake's voxel size for `resolution` (checkControlHandles) and the
// control cage made (makeControlCage). Throws what those throw.
struct ControlCage {
  ControlHandles handles;
  Cage control;
};
ControlCage loadControlCage(const Cage& cage, const std::string& handlesPath, int resolution);

// Marks the handle samples of a voxelised control cage Dirichlet (docs/handles.md "Samples"):
// every sample within infinity-norm distance 1 voxel of a handle (the corners of every cell a
// handle passes through, so trilinear sampling on the handle reads handle samples only). Its
// value row: the hat weights of the handle at p, the nearest handle point, plus the cage's mean
// value coordinates MVC(s) - MVC(p), which sum to 0 and carry s - p, so each row sums to 1 and
// reproduces its sample's position exactly (to rounding): linear precision is kept. Returns the
// number of samples marked and sets minValue to the smallest entry of their rows. Throws Error(DataError, handlesPath) when such a sample is not an
// interior sample (a handle too close to the cage for checkControlHandles to catch).
std::int64_t addHandleSamples(const Cage& controlCage, const ControlHandles& handles, CageVoxelization& vox,
                              const std::string& handlesPath, double& minValue);

}  // namespace cagebake
