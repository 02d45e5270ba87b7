// The samples trilinear sampling reads inside the cage (docs/harmonic.md "Exterior band").
//
// A point inside the cage reads the 8 samples at the corners of its trilinear cell (the cube
// between 8 neighbouring samples). Where the cell has an inside corner, all 8 lie within one
// voxel of an inside sample, so the usual band covers them; but a cell that the cage surface
// only clips (a sharp tip, a wedge or rod thinner than a voxel) can have every corner outside
// and far from any inside sample. This marks the corners of every cell a cage triangle touches,
// so the band can give them values.
#pragma once

#include <cstdint>
#include <vector>

#include "cagebake/bake/bake_domain.h"
#include "cagebake/grids/cage.h"

namespace cagebake {

// One byte per sample of the domain (flat index order): 1 at every corner of a trilinear cell
// that some cage triangle touches (conservative: touching counts), else 0.
std::vector<std::uint8_t> surfaceCellCorners(const Cage& cage, const BakeDomain& domain);
// The same samples as a sorted list of flat indices (memory ~ the surface, not the box).
std::vector<std::int64_t> surfaceCellCornerSamples(const Cage& cage, const BakeDomain& domain);

// Whether triangle (a, b, c) touches the axis-aligned box of half-width `half` centred at the
// origin (separating axes: the 3 box axes, the triangle's normal, the 9 edge-axis crosses).
bool triangleTouchesBox(const Vec3& a, const Vec3& b, const Vec3& c, double half);

}  // namespace cagebake
