// The regular sample grid of a harmonic bake (docs/harmonic.md, "Domain").
//
// Samples sit at voxel centres: sample (i, j, k), 0 <= i < dims[0] etc., is at world position
// origin + h (i, j, k), which is also OpenVDB index coordinate (i, j, k) under the bake's
// transform (scale h, translation origin). All indices are >= 0, so a grid's index bounding
// box never straddles the origin (one top-level node table per grid).
//
// h = (longest side of the cage's bounding box) / resolution. Along each axis the grid covers
// ceil(extent / h) voxels around the box, centred on it, plus `margin` samples on each side, so
// every sample within `margin` - 0.5 voxels of the box exists and the outermost samples are
// always outside the cage.
#pragma once

#include <array>
#include <cstdint>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/grid_layout.h"
#include "cagebake/grids/vec3.h"

namespace cagebake {

// OpenVDB refuses a scale transform whose determinant h^3 is below 3e-15 (math/Maps.h), i.e.
// voxels smaller than 1.44e-5 world units; a bake needs h >= this (with a little margin).
constexpr double kMinBakeVoxelSize = 1.5e-5;

// The bake file's layout (grids/grid_layout.h: resolution, margin, voxelSize, origin = the world
// position of sample (0, 0, 0), dims = samples per axis) with the solver's index arithmetic: a
// BakeDomain is written as its layout by slicing (`meta.layout = domain`) and made from a file's
// layout as `BakeDomain{layout}`, exactly.
struct BakeDomain : BakeGridLayout {
  std::int64_t sampleCount() const { return index().count(); }
  std::int64_t flatIndex(std::int32_t i, std::int32_t j, std::int32_t k) const { return index().flat(i, j, k); }
  void coordinates(std::int64_t s, std::int32_t& i, std::int32_t& j, std::int32_t& k) const {
    const auto c = index().ijk(s);
    i = std::int32_t(c[0]);
    j = std::int32_t(c[1]);
    k = std::int32_t(c[2]);
  }
  // Index-space position (in voxels, samples at integers) of a world point, and back.
  Vec3 toIndex(const Vec3& world) const { return (1.0 / voxelSize) * (world - origin); }
  Vec3 toWorld(const Vec3& index) const { return origin + voxelSize * index; }
};

constexpr int kMinResolution = 4;
constexpr int kMaxResolution = 4096;
// `cagebake bake`'s and cagebake.bake's --resolution when none is given (docs/cli.md "bake"): the
// one place it is set (HarmonicFileOptions, the CLI's SolveOptions, the Python defaults read it).
constexpr int kDefaultResolution = 128;
constexpr int kDefaultMargin = 4;  // >= 2 band samples + 1 for trilinear cells + 1 spare

// Throws std::invalid_argument for a resolution outside [kMinResolution, kMaxResolution].
BakeDomain makeBakeDomain(const Cage& cage, int resolution, int margin = kDefaultMargin);

}  // namespace cagebake
