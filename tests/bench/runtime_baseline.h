// Naive baselines for the runtime benchmark (runtime_bench.cpp), the way a first
// implementation would do it: per vertex a std::map of weights, every weight grid sampled with
// OpenVDB's uncached tree().getValue at the 8 corners, scalar loops, one thread.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "cagebake/grids/vec3.h"
#include "cagebake/runtime/harmonic_bake_file.h"

namespace cagebake::bench {

using NaiveWeights = std::vector<std::map<std::uint32_t, double>>;

// Trilinear weights of every grid (bake opened with keepGrids), normalised, the K largest kept
// (K = 0: all non-zero), renormalised. Points outside the grid get an empty map.
NaiveWeights naiveBind(const HarmonicBakeFile& bake, const std::vector<Vec3>& points, int maxInfluences);

// x' = x + sum_i w_i (c'_i - c_i), one map walk per vertex.
void naiveDeform(const NaiveWeights& w, const std::vector<Vec3>& rest, const std::vector<Vec3>& restCage,
                 const std::vector<Vec3>& posed, std::vector<Vec3>& out);

// The same trilinear sampling with OpenVDB's cached accessors (one per grid per task) into
// dense rows: the "sample the grids directly" alternative to the flat table. TBB-parallel.
void accessorSample(const HarmonicBakeFile& bake, const std::vector<Vec3>& points, std::vector<double>& dense);

// The previous reader of HarmonicBakeFile::open, as a baseline for opening: the grids read
// with io::File (a few readers, each its own io::File, no delayed loading), each checked
// against its cagebake.checksum, every tree kept in memory (all 118 of the Ogre's at once).
// Returns the active voxels read. Only the reading: the table built from the trees was the same.
std::size_t ioFileReadGrids(const std::string& path);

}  // namespace cagebake::bench
