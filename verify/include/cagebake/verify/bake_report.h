// The HTML report of `cagebake verify BAKE --report DIR` (docs/verify.md, "Report"):
// DIR/index.html (self-contained: inline CSS, no network, no external scripts) and the PNG
// pictures next to it:
//
//   slice_w<i>_bake.png   weight grid w.<i> on an axis-aligned plane of samples through cage
//                         vertex i (of the planes within a voxel of it, the one where the grid
//                         stores most values at interior samples), interior samples only, the
//                         cage's cross-section drawn over it
//   slice_w<i>_mvc.png    mean value coordinate lambda_i (bake/mean_value.h) at the same samples
//   slice_w<i>_levels.png version 2 (adaptive) only: the same samples coloured by the level the
//                         runtime samples there (level 0 the finest; the legend in index.html)
//   levels_<x|y|z>.png    version 2 only: the middle sample plane along each axis coloured by level
//   colorbar.png          the shared colour scale (negative values in red, [0, 1] in viridis)
//   linear_error_histogram.png   log10 of the linear-precision error over interior samples
//
// Version 2: the slice's samples in coarse regions show the coarse level's trilinear field, and
// the weight pictures outline each level's region (a dark line between samples of two levels).
// One pixel per sample, magnified by a whole factor (at most 16) to about 360 pixels.
// Everything is deterministic: the same bake and options give the same files.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/cage.h"
#include "cagebake/verify/bake_checks.h"
#include "cagebake/verify/bake_grid_table.h"
#include "cagebake/verify/png_image.h"

namespace cagebake {

// A plane of samples through cage vertex `vertex`: sample index `index` along `axis`; the
// picture's horizontal axis is `axisU` (right), vertical `axisV` (up).
struct WeightSlice {
  std::size_t vertex = 0;
  int axis = 2, axisU = 0, axisV = 1;
  int index = 0;                // sample index along axis
  double position = 0.0;        // world coordinate of the plane
  int width = 0, height = 0;    // samples along axisU, axisV
  std::size_t storedInPlane = 0;  // non-zero stored w_vertex at interior samples of the plane (what chose it)
  // width x height, row v (from the bottom) then u: 1 at interior samples.
  std::vector<std::uint8_t> inside;
  std::vector<double> bake, mvc;  // w_vertex (stored) and lambda_vertex at interior samples, 0 elsewhere
  // Per sample: the level the runtime samples there (sampleLevel), -1 outside. Version 2: the
  // samples of coarse regions count as interior (inside = 1), with the coarse field as `bake`.
  std::vector<std::int8_t> level;
  int levels = 1;                 // the bake's levels
  std::vector<std::size_t> levelSamples;  // per level: samples of the plane it holds
  double bakeMin = 0, bakeMax = 0, mvcMin = 0, mvcMax = 0;  // over interior samples
  // The cage's cross-section: segments (u0, v0, u1, v1) in sample units of axisU / axisV
  // (u = (x_axisU - origin_axisU) / voxelSize). Triangles lying in the plane add none; their
  // outline comes from the neighbours that leave it.
  std::vector<std::array<double, 4>> segments;
};
WeightSlice makeWeightSlice(const BakeGridTable& table, const Cage& cage, std::size_t vertex);
// The middle sample plane along `axis` (index dims / 2): inside, level and segments only (no
// weights; vertex 0 nominally), for the levels pictures.
WeightSlice makeLevelSlice(const BakeGridTable& table, const Cage& cage, int axis);

// The `count` vertices with the largest support (interior samples where w_i >= 1e-3; ties to
// the smaller index), largest first.
std::vector<std::size_t> largestSupportVertices(const BakeGridTable& table, std::size_t count);

// The colour of level k in the levels picture (0 the finest), of `levels`.
Rgb levelColour(int level, int levels);

// Colours: w < -deadZone red (darker for larger |w|, full at -negativeScale), [0, 1] viridis.
Rgb weightColour(double w, double negativeScale, double deadZone);

struct BakeReportInput {
  std::string file;
  std::vector<std::pair<std::string, std::string>> figures;  // the "Figures" table, in order
  std::vector<BakeCheck> checks;
  std::vector<std::size_t> vertices;  // slices to draw
  const std::vector<double>* linearErrors = nullptr;  // interior samples, relative
  double linearThreshold = 1e-5;
  double deadZone = 1e-7;  // |w| below it drawn as 0 (the --min-weight tolerance)
  std::string toolVersion;
};

// Writes the pictures, then index.html (atomically each, so index.html only appears once the
// pictures are there). DIR is created when missing (its parent must exist); then the returned
// guard removes DIR and what was written into it when it is destroyed before keep(): call
// keep() once the command's other outputs are written too (null when DIR existed). Throws
// Error(CannotCreate, DIR, ...) when it cannot be written.
std::unique_ptr<CreatedDirectory> writeBakeReport(const std::string& dir, const BakeGridTable& table, const Cage& cage,
                                                  const BakeReportInput& input);

}  // namespace cagebake
