// The adaptive bake's voxelisation (docs/harmonic.md "Sparse adaptive input"): the same exact
// crossings, boundary values, cuts and classes as voxelizeCage (cage_voxelizer.h), but the
// classes stored sparsely (sample_blocks.h) and the cuts found from the crossings alone, so its
// memory and time grow with the cage's surface, not the box's volume. Wherever both exist the two
// agree bitwise: every sample's class, the cuts (same order), the crossing rows.
//
// Differences from voxelizeCage: no repaired segments (an inside-outside segment without a
// crossing would be a disagreement between the axes, which the exact perturbation rules out and
// the tests check on every test cage); samples past the surface blocks are never visited.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "cagebake/bake/cage_voxelizer.h"
#include "sample_blocks.h"

namespace cagebake {

struct SparseCageVoxelization {
  BakeDomain domain;
  harmonic::BlockClasses classes;       // surface blocks: every block within `reach` samples of a triangle
  std::vector<harmonic::Cut> cuts;      // as voxelizeCage's system.cuts, same order
  harmonic::BoundaryValues boundaryValues;
  // Dirichlet samples the caller added (interior control handles, sparse_handles.h), sorted by
  // sample; the voxeliser itself makes none (the tiny-theta rule's come with the system).
  std::vector<harmonic::DirichletSample> dirichlet;
  std::array<AxisCrossings, 3> axes;
  std::int64_t insideSamples = 0;
  double tinyTheta = 1e-3;
  int reach = 0;

  std::int64_t rowOf(int a, std::int64_t c) const;
  // For buildAdaptiveLayout / buildCompositeSystem; valid while this object lives.
  harmonic::SystemInputView input() const;
};

// Samples within `reach` (Chebyshev, in samples) of a triangle lie in surface blocks, whose
// classes are stored per sample. Throws std::invalid_argument for reach < 1.
SparseCageVoxelization voxelizeCageSparse(const Cage& cage, const BakeDomain& domain, double tinyTheta = 1e-3,
                                          int reach = 4);

// As wallCuts (cage_voxelizer.h), same order.
std::vector<harmonic::WallCut> wallCuts(const SparseCageVoxelization& vox, const Cage& cage);

// Bytes voxelizeCageSparse will hold (block table, a surface-block estimate from the cage's area,
// crossings, boundary rows, cuts).
std::size_t estimateSparseVoxelizationBytes(const Cage& cage, const BakeDomain& domain, int reach = 4);

}  // namespace cagebake
