#include "finite_check.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "cagebake/grids/error.h"
#include "cagebake/grids/huge_pages.h"

namespace cagebake::detail {

void requireFinite(const std::vector<double>& values, std::size_t columns, const std::string& what,
                   const std::string& model, const std::vector<std::uint32_t>* ids) {
  for (std::size_t k = 0; k < values.size(); ++k)
    if (!std::isfinite(values[k])) {
      const std::size_t p = k / columns;
      throw Error(ExitCode::Internal, model,
                  "internal error: non-finite " + what + " at point " + std::to_string(ids ? (*ids)[p] : p) +
                      " (a bug: please report it with the cage and model)");
    }
}

SparseRows denseToRows(std::vector<double>&& dense, std::size_t rows, std::size_t columns) {
  const double* values = dense.data();
  SparseRows out;
  out.offsets.assign(rows + 1, 0);
  // Two passes, each parallel over rows: count the non-zeros, then (after the prefix sum)
  // write them; the same entries in the same order as appendDense row by row.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rows, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t p = r.begin(); p != r.end(); ++p) {
      std::uint64_t n = 0;
      for (std::size_t k = 0; k < columns; ++k) n += values[p * columns + k] != 0.0;
      out.offsets[p + 1] = n;
    }
  });
  for (std::size_t p = 0; p < rows; ++p) out.offsets[p + 1] += out.offsets[p];
  detail::assignOnHugePages(out.columns, std::size_t(out.offsets[rows]), std::uint32_t(0));
  if (out.offsets[rows] == rows * columns) {  // no zero: the columns repeat 0..columns-1
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rows, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t p = r.begin(); p != r.end(); ++p)
        for (std::size_t k = 0; k < columns; ++k) out.columns[p * columns + k] = std::uint32_t(k);
    });
    out.values = std::move(dense);
    return out;
  }
  detail::assignOnHugePages(out.values, std::size_t(out.offsets[rows]), 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rows, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t p = r.begin(); p != r.end(); ++p) {
      std::uint64_t e = out.offsets[p];
      for (std::size_t k = 0; k < columns; ++k) {
        const double w = values[p * columns + k];
        if (w == 0.0) continue;
        out.columns[e] = std::uint32_t(k);
        out.values[e++] = w;
      }
    }
  });
  return out;
}

}  // namespace cagebake::detail
