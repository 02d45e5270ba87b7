// Planting defects in a good bake for the `verify` tests: the bake is read with OpenVDB, one
// thing is changed, and it is written back with the library's writeBakeFile (and the grids'
// checksums recomputed), so the file is well formed and only its numbers or its cage are wrong.
// The only CLI-test translation unit with OpenVDB headers.
#pragma once

#include <array>
#include <cstddef>
#include <string>

namespace cagebake_cli_test {

enum class BakeDefect {
  ScaleGrid,          // every stored value of w.<vertex> times `factor`
  SetValue,           // w.<vertex> at `sample` set to `value`
  ScaleBandValue,     // the exterior-band sample (cage.sdf >= 0) of w.<vertex> beside an interior sample with the
                      // largest |value|, times `factor` (-1: negated); `sample` gets its coordinates
  MoveCageVertex,     // rest cage vertex `vertex` moved by `offset` in the metadata, fingerprint recomputed
  StaleFingerprint,   // the same, but the old fingerprint kept (a damaged file)
  MissedTolerance,    // max_residual and residual_per_vertex[vertex] set to `factor` x residual_target
  // Version 2 (with `level` >= 0 the grid is w.<vertex>_level_<level>; ScaleGrid and SetValue too):
  ScaleLargestValue,  // the stored value of the grid with the largest |value| times `factor`; `sample` gets its fine
                      // sample coordinates
  BreakInterface,     // at the first hanging node of level 0 on a level-1 leaf cell (leaf order), + factor at cage
                      // vertices a and d and - factor at b and c, where v_a + v_d = v_b + v_c (a parallelogram of the
                      // cage): the partition of unity and linear precision stay exact, only the continuity breaks;
                      // `sample` gets the node
};

struct DefectSpec {
  BakeDefect kind = BakeDefect::ScaleGrid;
  std::size_t vertex = 0;
  double factor = 1.05;
  double value = 0.0;
  std::array<int, 3> sample{};       // index coordinates; {-1, -1, -1}: the centre of the grid
  std::array<double, 3> offset{0.05, 0.0, 0.0};
  int level = -1;                    // version 2: the grid's level (-1: version 1's w.<vertex>)
};

// Reads `in`, writes the defective copy to `out`. Aborts the test (gtest fatal failure) on error.
// `spec` is not const for ScaleBandValue, which reports the sample it changed.
void plantBakeDefect(const std::string& in, const std::string& out, DefectSpec& spec);

}  // namespace cagebake_cli_test
