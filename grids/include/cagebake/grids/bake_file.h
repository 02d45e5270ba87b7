// The bake file (.vdb): format constants and the metadata that makes it self-contained
// (docs/formats.md, "Bake"). OpenVDB-free; the grids live in bake_file_vdb.h.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cagebake/grids/mesh.h"
#include "cagebake/grids/vec3.h"

namespace cagebake {

constexpr const char* kBakeFormatName = "cagebake-harmonic-bake";
constexpr int kBakeFormatVersion = 1;
constexpr const char* kSignedDistanceGridName = "cage.sdf";

// Where the samples are: sample (i, j, k) is at origin + voxelSize (i, j, k), OpenVDB index
// coordinate (i, j, k).
struct BakeGridLayout {
  int resolution = 0;
  int margin = 0;
  double voxelSize = 0.0;
  Vec3 origin;
  std::array<std::int32_t, 3> dims{};
};

struct BakeMetadata {
  int formatVersion = kBakeFormatVersion;
  std::string toolVersion;
  std::string method = "harmonic";
  std::vector<Vec3> cageVertices;
  std::vector<Triangle> cageTriangles;
  std::string cageFingerprint;
  BakeGridLayout layout;
  double tolerance = 0.0;        // --tolerance
  double residualTarget = 0.0;   // the per-lane residual the solver stopped at
  double tinyTheta = 0.0;
  double pruneTolerance = 0.0;   // |w| below it is not stored (inactive, reads 0)
  double maxResidual = 0.0;      // worst lane, stopping norm
  int maxIterations = 0;
  double maxUnityError = 0.0;    // max |sum w - 1| at interior samples, before float rounding
  double maxLinearError = 0.0;   // max |sum w v - x| at interior samples, world units
  std::string statsJson;         // the full solver statistics (the --json "solver" object)
};

// "w.<index>", the index zero-padded to the width of the largest index (vertexCount - 1).
std::string weightGridName(std::size_t vertex, std::size_t vertexCount);

}  // namespace cagebake
