// The flat index of a box of samples (x fastest, then y, then z) and back: the one definition
// the bake's domain and file layout, the solver's systems, the band, the runtime's tables and
// verify use. Header-only.
#pragma once

#include <array>
#include <cstdint>

namespace cagebake {

// Sample (i, j, k) of a box of nx x ny x nz samples has flat index i + nx (j + ny k).
struct SampleIndex {
  std::int64_t nx = 0, ny = 0, nz = 0;

  SampleIndex() = default;
  SampleIndex(std::int64_t x, std::int64_t y, std::int64_t z) : nx(x), ny(y), nz(z) {}
  explicit SampleIndex(const std::array<std::int32_t, 3>& dims) : nx(dims[0]), ny(dims[1]), nz(dims[2]) {}

  std::int64_t count() const { return nx * ny * nz; }
  std::int64_t flat(std::int64_t i, std::int64_t j, std::int64_t k) const { return i + nx * (j + ny * k); }
  // (i, j, k) of flat index s, for 0 <= s < count().
  std::array<std::int64_t, 3> ijk(std::int64_t s) const { return {s % nx, (s / nx) % ny, s / (nx * ny)}; }
};

}  // namespace cagebake
