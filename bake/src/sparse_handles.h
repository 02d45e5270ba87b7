// Interior control handles in the adaptive bake (docs/handles.md "Adaptive bakes"): the same
// handle samples and value rows as addHandleSamples (control_handles.h) on the sparse
// voxelisation, so that the layout sees them as boundary samples and keeps level 0 around them.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "cagebake/bake/control_handles.h"
#include "sparse_voxelizer.h"

namespace cagebake {

// As addHandleSamples, on the sparse voxelisation: each handle sample's class becomes Dirichlet
// (its block stored per sample, BlockClasses::set) and its (sample, row) joins vox.dirichlet,
// sorted. Same rows, same errors (Error(DataError, handlesPath) for a handle sample that is not
// an interior unknown), same minValue.
std::int64_t addHandleSamplesSparse(const Cage& controlCage, const ControlHandles& handles, SparseCageVoxelization& vox,
                                    const std::string& handlesPath, double& minValue);

namespace detail {
// The shared core (control_handles.cpp): samples in flat order; isUnknown(flat) says whether a
// sample is an interior unknown, mark(flat, row) makes it Dirichlet with that value row.
std::int64_t addHandleSamplesWith(const Cage& control, const ControlHandles& h, const BakeDomain& domain,
                                  harmonic::BoundaryValues& boundaryValues, const std::string& path, double& minValue,
                                  const std::function<bool(std::int64_t)>& isUnknown,
                                  const std::function<void(std::int64_t, std::int32_t)>& mark);
}  // namespace detail

}  // namespace cagebake
