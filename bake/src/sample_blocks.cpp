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

void BlockClasses::set(std::int64_t i, std::int64_t j, std::int64_t k, SampleClass c) {
  if (i < 0 || j < 0 || k < 0 || i >= dims[0] || j >= dims[1] || k >= dims[2])
    throw std::out_of_range("BlockClasses::set: sample outside the grid");
  std::int32_t& t = table[std::size_t(blockIndex(i >> kClassBlockLog2, j >> kClassBlockLog2, k >> kClassBlockLog2))];
  if (t < 0) {  // a uniform block: store its classes
    const SampleClass all = SampleClass(-1 - t);
    const std::int64_t o[3] = {i & ~std::int64_t(kClassBlockSide - 1), j & ~std::int64_t(kClassBlockSide - 1),
                               k & ~std::int64_t(kClassBlockSide - 1)};
    t = std::int32_t(stored.size() / kClassBlockVolume);
    for (int z = 0; z < kClassBlockSide; ++z)
      for (int y = 0; y < kClassBlockSide; ++y)
        for (int x = 0; x < kClassBlockSide; ++x)
          stored.push_back(o[0] + x < dims[0] && o[1] + y < dims[1] && o[2] + z < dims[2] ? all : SampleClass::Outside);
  }
  const int m = kClassBlockSide - 1;
  stored[std::size_t(t) * kClassBlockVolume + std::size_t((i & m) + kClassBlockSide * ((j & m) + kClassBlockSide * (k & m)))] = c;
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
