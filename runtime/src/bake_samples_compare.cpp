// Two opened tables compared bit by bit (bake_samples_compare.h).
#include "cagebake/runtime/bake_samples_compare.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <cstring>

#include <fmt/format.h>

namespace cagebake {
namespace {

template <class T>
std::size_t countDifferent(const std::vector<T>& a, const std::vector<T>& b) {
  if (a.size() != b.size()) return 1;
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) n += std::memcmp(&a[i], &b[i], sizeof(T)) != 0;
  return n;
}

}  // namespace

BakeSamplesDifference compareBakeSamples(const BakeSamples& a, const BakeSamples& b) {
  BakeSamplesDifference d;
  const auto other = [&](const char* what, std::size_t n) {
    if (n == 0) return;
    if (d.first.empty()) d.first = fmt::format("{} differ ({} entries)", what, n);
    d.differingOther += n;
  };
  other("the layouts", a.layout.dims != b.layout.dims || a.vertexCount != b.vertexCount || a.blockDims != b.blockDims);
  other("the block slots", countDifferent(a.blockSlot, b.blockSlot));
  other("the slots' rows", countDifferent(a.slotRow, b.slotRow));
  other("the slots' cage.sdf values", countDifferent(a.slotSdf, b.slotSdf));
  other("the cut-cell flags", countDifferent(a.slotCellCut, b.slotCellCut));
  other("the rows' samples", countDifferent(a.rowSample, b.rowSample));
  other("the inside flags", countDifferent(a.rowInside, b.rowInside));
  other("the outside sdf", std::memcmp(&a.outsideSdf, &b.outsideSdf, sizeof(float)) != 0);
  if (a.rows() != b.rows() || a.vertexCount != b.vertexCount || d.differingOther > 0) return d;

  const std::size_t V = a.vertexCount, rows = a.rows();
  struct Count {
    std::size_t n = 0;
    std::size_t firstRow = SIZE_MAX;
  };
  const Count c = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, rows, 1024), Count{},
      [&](const tbb::blocked_range<std::size_t>& r, Count acc) {
        for (std::size_t row = r.begin(); row != r.end(); ++row) {
          const float *x = a.weights(std::int64_t(row)), *y = b.weights(std::int64_t(row));
          if (std::memcmp(x, y, V * sizeof(float)) == 0) continue;
          for (std::size_t i = 0; i < V; ++i) acc.n += std::memcmp(x + i, y + i, sizeof(float)) != 0;
          if (row < acc.firstRow) acc.firstRow = row;
        }
        return acc;
      },
      [](Count x, const Count& y) {
        x.n += y.n;
        if (y.firstRow < x.firstRow) x.firstRow = y.firstRow;
        return x;
      });
  d.differingWeights = c.n;
  if (c.n > 0) {
    const auto ijk = a.coordinates(std::int64_t(c.firstRow));
    d.first = fmt::format("{} stored weights differ, the first at sample ({}, {}, {})", c.n, ijk[0], ijk[1], ijk[2]);
  }
  return d;
}

}  // namespace cagebake
