// Inside/outside classification of the bake samples and the exact boundary crossings of every
// axis segment (docs/harmonic.md, "Voxelisation"). Pure C++ on flat arrays.
//
// Every cage triangle is rasterised along the three axes: each grid line through its
// footprint gives one crossing {position along the line, orientation sign, triangle,
// barycentric coordinates}. All decisions are exact for the cage snapped to a fixed-point
// lattice of 2^-24 voxel (samples are lattice points): edge functions and crossing positions
// are evaluated in 128-bit integers, and every tie is broken by one symbolic perturbation of
// the sample points, p + (e1, e2, e3) with e1 >> e2 >> e3 > 0, shared by all triangles and all
// three axes. So each grid line crosses the surface exactly as often as a line infinitesimally
// beside it (no gaps at shared edges or vertices, no double counts), and the three axes agree
// about every sample, also samples exactly on faces, edges or vertices. The barycentric
// coordinates (from the exact edge functions) apply to the exact cage vertices for the boundary
// values; the snapping moves crossings by at most ~1e-7 voxel.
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
// A segment from an inside to an outside sample always has a crossing (the perturbation makes
// the axes consistent); should one ever lack it, it takes the nearest crossing on its line,
// theta clamped (counted in repairedSegments, tested to stay 0).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "cagebake/bake/bake_domain.h"
#include "cagebake/bake/exterior_band.h"
#include "cagebake/bake/laplace_system.h"
#include "cagebake/grids/cage.h"

namespace cagebake {

struct AxisCrossing {
  double position;              // index-space coordinate along the line's axis (rounded)
  std::int64_t floorPosition;   // floor of the exact position (on the snapped cage)
  bool onSample;                // the exact position is an integer (= floorPosition): a sample
  std::int32_t triangle;
  std::int32_t sign;            // +1: the outward normal points along +axis (the line leaves)
  std::array<double, 3> bary;   // barycentric coordinates on the triangle, sum 1, >= 0

  // Exact comparisons with sample i (an integer position along the line).
  bool atOrBefore(std::int64_t i) const { return onSample ? floorPosition <= i : floorPosition < i; }
  bool atOrAfter(std::int64_t i) const { return floorPosition >= i; }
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

// The axis segments between two exterior samples that cross the cage at least twice (walls
// thinner than a voxel), one WallCut per end (exterior_band.h), `opposite` from the crossings'
// face normals in `cage` (the cage vox was made from). Needs vox.axes and the classes.
std::vector<harmonic::WallCut> wallCuts(const CageVoxelization& vox, const Cage& cage);

}  // namespace cagebake
