// BakeDomain (the solver's sample grid, bake_domain.h) <-> BakeGridLayout (the bake file's,
// grids/bake_file.h): the same index space in two types until there is one. Header-only.
#pragma once

#include "cagebake/bake/bake_domain.h"
#include "cagebake/grids/bake_file.h"

namespace cagebake {

// The same index space as the bake file's layout (grids/bake_file.h) and back: every field
// copied as it is, so a round trip is exact. Throws nothing.
inline BakeGridLayout gridLayoutOf(const BakeDomain& d) {
  BakeGridLayout layout;
  layout.resolution = d.resolution;
  layout.margin = d.margin;
  layout.voxelSize = d.voxelSize;
  layout.origin = d.origin;
  layout.dims = d.dims;
  return layout;
}
inline BakeDomain bakeDomainOf(const BakeGridLayout& layout) {
  BakeDomain d;
  d.resolution = layout.resolution;
  d.margin = layout.margin;
  d.voxelSize = layout.voxelSize;
  d.origin = layout.origin;
  d.dims = layout.dims;
  return d;
}

}  // namespace cagebake
