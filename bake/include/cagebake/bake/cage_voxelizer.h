// Inside/outside classification of the bake samples and the exact boundary crossings of every
// axis segment (docs/harmonic.md, "Voxelisation"). Pure C++ on flat arrays.
//
// Every cage triangle is rasterised along the three axes: each grid line through its
// footprint gives one crossing {position along the line, orientation sign, triangle,
// barycentric coordinates}. The point-in-triangle decision is exact: cage vertices are snapped
// to a fixed-point lattice of 2^-24 voxel (grid lines are lattice lines), the edge functions are
// evaluated in 128-bit integers, and a zero is decided by a symbolic perturbation of the line
// (u + eps, v + eps^2), the same for every triangle. On a watertight cage each grid line
// therefore crosses the surface exactly as often as a line infinitesimally beside it: no gaps
// at shared edges or vertices, no double counts. Crossing positions and barycentric coordinates
// are computed in double from the snapped edge functions and the exact cage vertices.
//
// Classification: a sample is inside when the winding number of the x-line through it,
// accumulated over the crossings at positions <= its own, is > 0. A sample exactly on the
// surface is thus decided as the point just past it in +x, and then gets a cut with theta = 0
// (the tiny-theta rule makes it a Dirichlet sample with the surface value).
//
// Cuts: on every line, for each pair of neighbouring samples, the crossings between them (closed
// interval) give a cut to each inside end: theta to the nearest crossing from that end, with the
// boundary value row of that crossing. Two inside samples with crossings between them (a gap or
// wall thinner than a voxel) are both cut and not coupled, so nothing leaks across thin features.
// A segment from an inside to an outside sample with no crossing in it can only come from a
// rounding tie between axes; it takes the nearest crossing on its line, theta clamped (counted in
// repairedSegments).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "cagebake/bake/bake_domain.h"
#include "cagebake/bake/laplace_system.h"
#include "cagebake/grids/cage.h"

namespace cagebake {

struct AxisCrossing {
  double position;              // index-space coordinate along the line's axis
  std::int32_t triangle;
  std::int32_t sign;            // +1: the outward normal points along +axis (the line leaves)
  std::array<double, 3> bary;   // barycentric coordinates on the triangle, sum 1, >= 0
};

// Crossings of all lines along one axis a. Line (j, k) runs along a with coordinate j on axis
// (a+1)%3 and k on (a+2)%3; its index is j + dims[(a+1)%3] * k and its crossings, sorted by
// (position, triangle), are [lineStart[line], lineStart[line+1]).
struct AxisCrossings {
  int axis = 0;
  std::vector<std::int64_t> lineStart;
  std::vector<AxisCrossing> crossings;
};

struct CageVoxelization {
  BakeDomain domain;
  // Input for buildLaplaceSystem: classes (Unknown inside, Outside elsewhere) and cuts; no
  // Dirichlet samples (the tiny-theta rule makes them).
  harmonic::LaplaceSystemInput system;
  // One row per crossing, crossing index order (axis 0 first), with the 3 hat-function values
  // (columns = cage vertices).
  harmonic::BoundaryValues boundaryValues;
  std::array<AxisCrossings, 3> axes;
  std::int64_t insideSamples = 0;
  std::int64_t repairedSegments = 0;

  // Global crossing index (= boundary value row) of crossing c of axis a.
  std::int64_t rowOf(int a, std::int64_t c) const;
};

// Bytes the voxelisation will hold for this domain before it is run (classes, a crossing
// estimate from the cage's projected areas, cuts).
std::size_t estimateVoxelizationBytes(const Cage& cage, const BakeDomain& domain);

CageVoxelization voxelizeCage(const Cage& cage, const BakeDomain& domain, double tinyTheta = 1e-3);

}  // namespace cagebake
