// The cage's signed distance grid `cage.sdf` of a bake (OpenVDB's mesh-to-volume), with its sign
// made to agree with the bake's exact inside/outside classification at every sample: OpenVDB
// decides the sign by a flood fill, which can disagree at samples on or very near the surface
// and inside features thinner than a voxel (docs/harmonic.md, "Voxelisation").
#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>
#include <functional>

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

// The adaptive bake's cage.sdf: a narrow band, `exteriorVoxels` outside and `interiorVoxels`
// inside the surface (OpenVDB's sparse level set; the deep interior is inactive tiles at minus
// the background), so its memory grows with the surface. Signs as makeCageSignedDistance's:
// every active voxel that `inside(flat sample index)` calls outside is made positive, and every
// non-Band sample of `valued` (planValuedSamplesSparse: the interior samples within 2 of an
// exterior one) negative. Interior samples deeper than that keep OpenVDB's sign (its flood fill
// is only fragile next to the surface and inside sub-voxel features, which lie in the band).
openvdb::FloatGrid::Ptr makeCageSignedDistanceBand(const Cage& cage, const BakeGridLayout& layout,
                                                   const harmonic::ValuedSamples& valued,
                                                   const std::function<bool(std::int64_t)>& inside, SignFixes& fixes,
                                                   float exteriorVoxels = 3.0f, float interiorVoxels = 3.0f);

}  // namespace cagebake
