// The adaptive bake's a-posteriori checks at one stored interior node (adaptive_bake.cpp), shared
// with the merge of adaptive parts (merge_bake.cpp), which must fold them bit for bit as the
// whole bake does. Header-only.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "cagebake/grids/vec3.h"

namespace cagebake::detail {

// A stored node of level `level` (level-index coordinates c, each < 2^19) as one int64, the
// "samples" of a version-2 part's check sums (docs/farm.md "Adaptive parts").
inline std::int64_t adaptiveNodeKey(int level, const std::array<std::int32_t, 3>& c) {
  return (std::int64_t(level) << 57) | std::int64_t(c[0]) | (std::int64_t(c[1]) << 19) | (std::int64_t(c[2]) << 38);
}
inline int adaptiveNodeLevel(std::int64_t key) { return int(key >> 57); }
inline std::array<std::int32_t, 3> adaptiveNodeCoords(std::int64_t key) {
  const std::int64_t m = (std::int64_t(1) << 19) - 1;
  return {std::int32_t(key & m), std::int32_t((key >> 19) & m), std::int32_t((key >> 38) & m)};
}

// max |sum w - 1| and max |sum w v - x| (v and x about the cage's bounding-box centre) at the
// node: level l's node c is at origin + 2^l voxelSize c.
inline void foldAdaptiveNodeCheck(const Vec3& origin, double voxelSize, int level, const std::array<std::int32_t, 3>& c,
                                  const Vec3& centre, double unity, const double* linear, double& unityError,
                                  double& linearError) {
  const double h = voxelSize * double(1 << level);
  const Vec3 x = origin + h * Vec3(c[0], c[1], c[2]) - centre;
  unityError = std::max(unityError, std::fabs(unity - 1.0));
  linearError = std::max(linearError, norm(Vec3(linear[0], linear[1], linear[2]) - x));
}

}  // namespace cagebake::detail
