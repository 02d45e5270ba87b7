// Partial bakes (docs/farm.md): one range of cage vertices of a whole version-1 bake, written
// as a valid .vdb that `cagebake merge` turns, with the other parts, into a file bitwise the
// whole bake's. A part solves the whole bake's blocks of lane-width vertices that hold a vertex
// of its range (so every block and lane report is the whole bake's) and stores:
//   - the weight grids of its range, as the whole bake writes them;
//   - cage.sdf, when its range holds vertex 0;
//   - per solved block, the block's partial check sums at every interior sample
//     (HarmonicBakeOptions::blockSums), from which the merge folds the whole bake's
//     max |sum w - 1| and max |sum w v - x| bit for bit;
//   - the solver statistics of its blocks and vertices, and the whole bake's identity.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "cagebake/bake/harmonic_bake.h"
#include "cagebake/grids/bake_file.h"

namespace cagebake {

struct SignFixes;  // cage_sdf.h

// Cage vertices first..last, both included, 0-based.
struct VertexRange {
  int first = 0;
  int last = -1;
  int count() const { return last - first + 1; }
};

// Part `index` (0-based) of `parts` balanced by blocks: the bake's ceil(vertices / blockLanes)
// blocks are dealt out in order, floor(index * blocks / parts) .. floor((index + 1) * blocks /
// parts) - 1 to this part, so no block is solved twice. Throws Error(Usage, option) when parts
// is < 1, more than the blocks, or index is outside [0, parts).
VertexRange balancedPart(int index, int parts, int vertices, int blockLanes, const std::string& option = "--vertices");

// "A-B" (0 <= A <= B < vertices) or "i/n" (balancedPart). Throws Error(Usage, option, ...) for
// anything else.
VertexRange parseVertexRange(const std::string& text, int vertices, int blockLanes, const std::string& option = "--vertices");

// The identity of the whole bake a part belongs to (cagebake.part_bake): canonical JSON of the
// tool version, cage fingerprint and vertex count, and every option that changes the file
// (resolution, tolerance, iteration cap, prune tolerance, effective edge refinement, block
// width, allow-inexact) and, with control handles, controlHandlesIdentity (control_handles.h;
// the key is absent without handles). Parts of one bake have the same text.
std::string partBakeIdentity(const std::string& toolVersion, const std::string& cageFingerprint, int vertices,
                             int resolution, double tolerance, int maxIterations, double prune,
                             const std::string& edgeRefinement, int blockLanes, bool allowInexact,
                             const std::string& handles = {});

// The check sums of a part's solved blocks at the interior (non-band) valued samples.
struct PartialCheckSums {
  std::vector<std::int64_t> samples;  // flat sample indices, valued order
  struct Block {
    int firstVertex = 0, lanes = 0;
    std::vector<double> unity;   // one per sample
    std::vector<double> linear;  // three per sample
  };
  std::vector<Block> blocks;  // in block order

  // HarmonicBakeOptions::blockSums: keeps the interior samples' sums of one block.
  void add(const BakeBlock& block, const double* unity, const double* linear, const HarmonicBake& bake);
  // The cagebake.part_checks bytes (little-endian; docs/farm.md): "CBPCHK01", int64 samples n,
  // int64 blocks K, n int64 sample indices, per block int64 first vertex, int64 lanes, n
  // doubles unity, 3n doubles linear; then the FNV-1a 64 hash of everything before it.
  std::string encode() const;
  // Throws Error(DataError, path, ...) for bytes that are not such a blob or fail the hash.
  static PartialCheckSums decode(const std::string& path, const std::string& bytes);

  // The same blob's arrays in place, not copied (merge: tens of MB per part at 256); valid while
  // the bytes live. Checked as decode checks them (same throws).
  struct View {
    std::size_t samples = 0;             // n
    const char* sampleBytes = nullptr;   // n int64
    struct Block {
      int firstVertex = 0, lanes = 0;
      const char* unity = nullptr;   // n doubles
      const char* linear = nullptr;  // 3n doubles
    };
    std::vector<Block> blocks;
    static double at(const char* doubles, std::size_t i) {
      double v;
      std::memcpy(&v, doubles + 8 * i, 8);
      return v;
    }
  };
  static View view(const std::string& path, const std::string& bytes);
};

// The cagebake.part_* metadata and the part's own statistics (writeHarmonicBake with
// BakeWriteOptions::partial): solver_stats lists the solved blocks and, from iterations and
// residuals per vertex, only the range's; max_residual is the range's; max_unity_error and
// max_linear_error are -1 (only the merge knows them). Throws Error(Resources) when the check
// sums exceed the 2 GiB an OpenVDB metadata entry holds (bake in more parts).
void fillPartialMetadata(BakeMetadata& meta, const HarmonicBake& bake, const SignFixes& fixes, VertexRange range,
                         const std::string& partBake, const PartialCheckSums& checks);

}  // namespace cagebake
