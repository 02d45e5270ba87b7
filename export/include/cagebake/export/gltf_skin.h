// A bound model as a glTF 2.0 skin (written with tinygltf): harmonic and mean value
// deformation x' = x + sum_i w_i (c'_i - c_i) is linear blend skinning with one
// translation-only joint per cage vertex (docs/export.md).
//
// The file holds, all in buffer 0:
//   node 0  "model": the mesh (POSITION = the rest points, NORMAL = area-weighted vertex normals
//           of its triangles, (0, 0, 1) for a point on no face; indices = the model's faces fan-
//           triangulated as triangulate() does; a point list becomes a POINTS primitive without
//           normals) with JOINTS_n / WEIGHTS_n from SkinInfluences, skin 0; no transform;
//   node 1  "cage": the joints' common parent (the skin's skeleton), no transform;
//   node 2+i "cage.<i>": joint i, translation float(c_i); its inverse bind matrix the
//           translation -float(c_i), so the rest pose is the identity in float arithmetic;
//   with poses: animation "poses", one LINEAR sampler per joint over times k / fps
//           (k = 0 .. #poses-1), its translation channel the posed vertex float(c'_i).
// Positions and matrices are float32 (the format's); joint indices unsigned byte for at most
// 256 joints, else unsigned short; indices unsigned short below 65536 points, else unsigned int.
#pragma once

#include <string>
#include <vector>

#include "cagebake/export/skin_influences.h"
#include "cagebake/grids/mesh.h"

namespace cagebake {

struct GltfSkinScene {
  const PolygonMesh* model = nullptr;           // the rest model
  const std::vector<Vec3>* restCage = nullptr;  // #V joints
  const SkinInfluences* influences = nullptr;   // one point per model point
  std::vector<std::vector<Vec3>> poses;         // each #V posed cage vertices; empty: no animation
  double fps = 24.0;                            // keyframes per second (> 0)
  std::string generator;                        // asset.generator
};

// The file's bytes: binary glTF (.glb) when `binary`, else .gltf JSON with the buffer inline as a
// base64 data URI. Throws std::invalid_argument for inconsistent sizes or a non-positive fps,
// std::runtime_error when tinygltf fails to serialise.
std::string gltfSkinBytes(const GltfSkinScene& scene, bool binary);

}  // namespace cagebake
