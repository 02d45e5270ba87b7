// What the sparse-against-dense tests compare with (sparse_input_test.cpp, sparse_handles_test.cpp):
// doubles bit for bit, and the sparse voxelisation's classes against the dense one's.
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

#include "cagebake/bake/bake_domain.h"
#include "sample_blocks.h"

namespace cagebake::testing {

inline bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Samples of the grid whose class differs between the sparse and the dense voxelisation.
inline std::int64_t classMismatches(const harmonic::BlockClasses& sparse, const std::vector<harmonic::SampleClass>& dense,
                                    const BakeDomain& d) {
  std::int64_t mismatches = 0;
  for (std::int32_t k = 0; k < d.dims[2]; ++k)
    for (std::int32_t j = 0; j < d.dims[1]; ++j)
      for (std::int32_t i = 0; i < d.dims[0]; ++i)
        mismatches += sparse.at(i, j, k) != dense[std::size_t(d.flatIndex(i, j, k))];
  return mismatches;
}

}  // namespace cagebake::testing
