// The cage's signed distance grid `cage.sdf` of a bake (OpenVDB's mesh-to-volume), with its sign
// made to agree with the bake's exact inside/outside classification at every sample: OpenVDB
// decides the sign by a flood fill, which can disagree at samples on or very near the surface
// and inside features thinner than a voxel (docs/harmonic.md, "Voxelisation").
#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>

#include "cagebake/bake/exterior_band.h"
#include "cagebake/grids/bake_file.h"
#include "cagebake/grids/cage.h"

namespace cagebake {

struct SignFixes {
  std::int64_t madeInside = 0;   // samples classified inside that OpenVDB had outside or inactive
  std::int64_t madeOutside = 0;  // samples OpenVDB had inside that are outside
};

// Exterior band `exteriorVoxels` (interior filled). Grid class level set, name cage.sdf.
openvdb::FloatGrid::Ptr makeCageSignedDistance(const Cage& cage, const BakeGridLayout& layout,
                                               const harmonic::ValuedSamples& valued, SignFixes& fixes,
                                               float exteriorVoxels = 3.0f);

}  // namespace cagebake
