// Where a bake's samples are (docs/formats.md, "Bake"): the bake file's layout, which the
// solver's BakeDomain (bake/bake_domain.h) extends with its index arithmetic. Header-only.
#pragma once

#include <array>
#include <cstdint>

#include "cagebake/grids/sample_index.h"
#include "cagebake/grids/vec3.h"

namespace cagebake {

// Sample (i, j, k) is at origin + voxelSize (i, j, k), OpenVDB index coordinate (i, j, k);
// dims samples per axis; resolution and margin as the bake was asked (bake_domain.h).
struct BakeGridLayout {
  int resolution = 0;
  int margin = 0;
  double voxelSize = 0.0;
  Vec3 origin;
  std::array<std::int32_t, 3> dims{};
  SampleIndex index() const { return SampleIndex(dims); }
};

}  // namespace cagebake
