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
};

struct DefectSpec {
  BakeDefect kind = BakeDefect::ScaleGrid;
  std::size_t vertex = 0;
  double factor = 1.05;
  double value = 0.0;
  std::array<int, 3> sample{};       // index coordinates; {-1, -1, -1}: the centre of the grid
  std::array<double, 3> offset{0.05, 0.0, 0.0};
};

// Reads `in`, writes the defective copy to `out`. Aborts the test (gtest fatal failure) on error.
// `spec` is not const for ScaleBandValue, which reports the sample it changed.
void plantBakeDefect(const std::string& in, const std::string& out, DefectSpec& spec);

}  // namespace cagebake_cli_test
