// Sparse sample classes (sample_blocks.h).
#include "sample_blocks.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace cagebake::harmonic {

std::int64_t BlockClasses::count(SampleClass c) const {
  if (c == SampleClass::Outside)  // stored samples past dims are Outside too: count the others
    return std::int64_t(dims[0]) * dims[1] * dims[2] - count(SampleClass::Unknown) - count(SampleClass::Dirichlet);
  std::int64_t n = 0;
  for (std::int64_t bz = 0; bz < blocks[2]; ++bz)
    for (std::int64_t by = 0; by < blocks[1]; ++by)
      for (std::int64_t bx = 0; bx < blocks[0]; ++bx) {
        const std::int32_t t = table[std::size_t(blockIndex(bx, by, bz))];
        if (t >= 0) {
          const auto first = stored.begin() + std::int64_t(t) * kClassBlockVolume;
          n += std::count(first, first + kClassBlockVolume, c);  // past dims: Outside, never Unknown/Dirichlet
          continue;
        }
        if (SampleClass(-1 - t) != c) continue;
        std::int64_t volume = 1;
        const std::int64_t b[3] = {bx, by, bz};
        for (int a = 0; a < 3; ++a)
          volume *= std::min<std::int64_t>(kClassBlockSide, dims[std::size_t(a)] - b[a] * kClassBlockSide);
        n += volume;
      }
  return n;
}

std::int64_t ClassLookup::count(SampleClass c) const {
  if (blocks) return blocks->count(c);
  const std::int64_t total = std::int64_t(dims[0]) * dims[1] * dims[2];
  return std::count(dense, dense + total, c);
}

SystemInputView SystemInputView::of(const LaplaceSystemInput& in) {
  const std::int64_t total = std::int64_t(in.nx) * in.ny * in.nz;
  if (std::int64_t(in.classes.size()) != total)
    throw std::invalid_argument("classes has " + std::to_string(in.classes.size()) + " entries, the grid " +
                                std::to_string(total));
  SystemInputView v;
  v.dims = {in.nx, in.ny, in.nz};
  v.classes.dims = v.dims;
  v.classes.dense = in.classes.data();
  v.cuts = &in.cuts;
  v.dirichlet = &in.dirichlet;
  v.tinyTheta = in.tinyTheta;
  return v;
}

}  // namespace cagebake::harmonic
