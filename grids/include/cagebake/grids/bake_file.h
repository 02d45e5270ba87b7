// The bake file (.vdb): format constants and the metadata that makes it self-contained
// (docs/formats.md, "Bake"). OpenVDB-free; the grids live in bake_file_vdb.h.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cagebake/grids/grid_layout.h"  // BakeGridLayout
#include "cagebake/grids/mesh.h"
#include "cagebake/grids/vec3.h"

namespace cagebake {

constexpr const char* kBakeFormatName = "cagebake-harmonic-bake";
constexpr int kBakeFormatVersion = 1;           // uniform bake: one grid per cage vertex
constexpr int kBakeFormatVersionAdaptive = 2;   // adaptive bake: one grid per cage vertex and level
constexpr int kBakeMaxLevels = 16;              // levels a version-2 reader accepts (1 .. this)
constexpr const char* kSignedDistanceGridName = "cage.sdf";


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
  // Version 2 (adaptive) only; a version-1 file reads as levels = 1 and empty vectors.
  int levels = 1;                         // cagebake.levels: level 0 (finest) .. levels - 1
  std::vector<std::int64_t> levelSamples; // cagebake.level_<k>_samples: stored nodes of level k
  std::vector<std::int64_t> levelLeaves;  // cagebake.level_<k>_leaves: leaf cells of level k
  // A partial bake (docs/farm.md; cagebake.part_* metadata, present only then): cage vertices
  // partFirst..partLast (inclusive) of the whole bake partBake names (partial_bake.h). Its
  // max_unity_error and max_linear_error are -1 (known only once merged).
  bool partial = false;
  std::int64_t partFirst = 0, partLast = -1;
  std::string partBake;    // cagebake.part_bake: the whole bake's identity (canonical JSON)
  std::string partChecks;  // cagebake.part_checks: the blocks' check sums (binary, partial_bake.h)
  // cagebake.table (optional): 1 when the file ends with the table section, the opened bake's
  // sample table as raw, block-checksummed arrays that bind reads instead of decoding the weight
  // grids (docs/formats.md "Table section"); 0 (absent) in older files and version-2 bakes.
  int tableVersion = 0;
  // cagebake.handles (optional; docs/handles.md): interior control handles, whose vertices are
  // the cage vertices from handles' cage_vertex_count on (referenced by no triangle), as
  // canonical JSON (control_handles.h encodeControlHandles); empty (absent) without handles.
  std::string handlesJson;
  // cagebake.part_table (optional, partial bakes only): 1 when the part ends with its table
  // slice, its weight grids' active values raw plus a CRC-32 of every grid's bytes, so that
  // merge copies the grids' bytes and builds the table section without decoding them
  // (docs/farm.md "Part table"); 0 (absent) in older parts, which merge decodes.
  int partTableVersion = 0;
};

constexpr int kBakeTableVersion = 1;      // the table section this build writes and reads
constexpr int kBakePartTableVersion = 1;  // the part table this build writes and reads

// "w.<index>", the index zero-padded to the width of the largest index (vertexCount - 1).
std::string weightGridName(std::size_t vertex, std::size_t vertexCount);
// Version 2: "<base>_level_<k>" (tools::MultiResGrid's naming), e.g. "w.07_level_1".
std::string levelGridName(const std::string& base, int level);
// Version 2: "leaves_level_<k>", the MaskGrid of level k's leaf cells.
std::string leafMaskGridName(int level);

}  // namespace cagebake
