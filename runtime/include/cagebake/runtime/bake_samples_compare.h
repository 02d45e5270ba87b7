// Whether two opened tables of one bake are the same, array by array and bit by bit: `verify`
// compares the table a bake's table section gives (what bind reads) with the one its weight grids
// give (what every other check reads), so that a section that disagrees with the grids, even one
// sealed with fresh checksums, fails verification (docs/verify.md "Table section").
#pragma once

#include <cstddef>
#include <string>

#include "cagebake/runtime/harmonic_bake_file.h"

namespace cagebake {

struct BakeSamplesDifference {
  std::size_t differingWeights = 0;  // stored weights whose bits differ (rows x cage vertices)
  std::size_t differingOther = 0;    // entries of the other arrays (layout, slots, rows, sdf, flags) that differ
  std::string first;                 // the first difference in words ("" when none)
  bool same() const { return differingWeights == 0 && differingOther == 0; }
};

// Compares every array of a and b (a table of another shape counts as one difference of the
// other arrays, and then the weights are not compared). Parallel; no exception.
BakeSamplesDifference compareBakeSamples(const BakeSamples& a, const BakeSamples& b);

}  // namespace cagebake
