#include "cagebake/bake/bake_domain.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cagebake {

BakeDomain makeBakeDomain(const Cage& cage, int resolution, int margin) {
  if (resolution < kMinResolution || resolution > kMaxResolution)
    throw std::invalid_argument("resolution " + std::to_string(resolution) + " outside [" +
                                std::to_string(kMinResolution) + ", " + std::to_string(kMaxResolution) + "]");
  BakeDomain d;
  d.resolution = resolution;
  d.margin = margin;
  const Vec3 extent = cage.boundsMax - cage.boundsMin;
  const double longest = std::max(extent.x, std::max(extent.y, extent.z));
  d.voxelSize = longest / resolution;
  double origin[3];
  for (int a = 0; a < 3; ++a) {
    // The 1e-9 keeps an exact multiple of h (the longest side) from gaining a voxel.
    const int covered = std::max(1, int(std::ceil(extent[a] / d.voxelSize - 1e-9)));
    d.dims[a] = covered + 2 * margin;
    const double centre = 0.5 * (cage.boundsMin[a] + cage.boundsMax[a]);
    origin[a] = centre - 0.5 * (d.dims[a] - 1) * d.voxelSize;
  }
  d.origin = {origin[0], origin[1], origin[2]};
  return d;
}

}  // namespace cagebake
