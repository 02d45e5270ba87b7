// Shared by the binds of this library: finite checks and dense-to-sparse rows.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "cagebake/grids/weights.h"

namespace cagebake::detail {

// Every value is finite, or this is a bug: never write NaN weights (points beyond the reach of
// the closed forms are refused before they are computed). Error(Internal) naming the point.
void requireFinite(const std::vector<double>& values, std::size_t columns, const std::string& what,
                   const std::string& model, const std::vector<std::uint32_t>* ids = nullptr);

// rows x columns row-major values as sparse rows keeping every entry that is not exactly zero
// (SparseRows::appendDense for each row), sized once and filled in parallel. When no entry is
// zero (mean value coordinates are positive inside and generic outside) `values` itself
// becomes the rows' values, moved, not copied: the fresh memory a copy would touch costs more
// than computing the coordinates (page faults, measured on the Ogre: see docs/cli.md).
SparseRows denseToRows(std::vector<double>&& values, std::size_t rows, std::size_t columns);

}  // namespace cagebake::detail
