// The runtime rule's trilinear cell over the levels of a bake (docs/runtime.md "Adaptive
// bakes"), for any table that can say which nodes of a level it stores: bind samples with it
// (bake_levels.cpp, over BakeSamples and BakeLevel) and `verify` checks with it (over its
// BakeGridTable and BakeLevelTable), so verify checks exactly the cells bind reads.
// Header-only and OpenVDB-free; nothing here allocates or throws.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace cagebake {

// The corners of one cell that enter the trilinear sum: their rows and their t_c divided by
// `present` (the sum of the t_c before dividing: 1 to rounding).
struct LevelCorners {
  int n = 0;
  std::int64_t rows[8];
  double t[8];
  double present = 0.0;
};

// The cell holding index position u (in units of the level's spacing; nodes at integers) on a
// level with `dims` nodes per axis, when every corner with t_c > 0 is stored (rowAt(i, j, k) >= 0
// for it): true and `out` set, the corners in the order c = 0 .. 7 (bit 0: +i, 1: +j, 2: +k).
// False, `out` partly written, when u is off the level, NaN or a needed corner is not stored.
template <class RowAt>
bool storedLevelCorners(const double u[3], const std::array<std::int32_t, 3>& dims, const RowAt& rowAt, LevelCorners& out) {
  std::int32_t base[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    if (!(u[a] > -1.0 && u[a] < double(dims[std::size_t(a)]))) return false;
    const double b = std::floor(u[a]);
    base[a] = std::int32_t(b);
    f[a] = u[a] - b;
  }
  double present = 0.0;
  int n = 0;
  for (int c = 0; c < 8; ++c) {
    const double t = ((c & 1) ? f[0] : 1.0 - f[0]) * ((c & 2) ? f[1] : 1.0 - f[1]) * ((c & 4) ? f[2] : 1.0 - f[2]);
    if (!(t > 0.0)) continue;
    const std::int64_t row = rowAt(base[0] + (c & 1), base[1] + ((c >> 1) & 1), base[2] + (c >> 2));
    if (row < 0) return false;
    out.rows[n] = row;
    out.t[n++] = t;
    present += t;
  }
  for (int k = 0; k < n; ++k) out.t[k] /= present;
  out.n = n;
  out.present = present;
  return n > 0;
}

// The first coarse level, finest first, whose cell at u (units of level-0 voxels) has every
// needed corner stored: its index in `coarse` (corners in `out`), or -1. Level k's position
// is u 2^-k (exact: a power of two). Coarse needs .level, .dims and .rowAt(i, j, k).
template <class Coarse>
int coarseLevelCorners(const double u[3], const std::vector<Coarse>& coarse, LevelCorners& out) {
  for (std::size_t l = 0; l < coarse.size(); ++l) {
    const Coarse& level = coarse[l];
    const double scale = std::ldexp(1.0, -level.level);
    const double uk[3] = {u[0] * scale, u[1] * scale, u[2] * scale};
    if (storedLevelCorners(uk, level.dims, [&level](std::int32_t i, std::int32_t j, std::int32_t k) { return level.rowAt(i, j, k); }, out))
      return int(l);
  }
  return -1;
}

// The level the runtime rule picks at u (units of level-0 voxels): 0 when level 0 (`fine`, with
// .rowAt(i, j, k), `fineDims` nodes) stores every needed corner of its cell, else 1 + the index in
// `coarse` of the level coarseLevelCorners finds, else -1. `out` holds the picked cell's corners.
template <class Fine, class Coarse>
int levelCorners(const double u[3], const Fine& fine, const std::array<std::int32_t, 3>& fineDims,
                 const std::vector<Coarse>& coarse, LevelCorners& out) {
  if (storedLevelCorners(u, fineDims, [&fine](std::int32_t i, std::int32_t j, std::int32_t k) { return fine.rowAt(i, j, k); }, out))
    return 0;
  const int l = coarseLevelCorners(u, coarse, out);
  return l < 0 ? -1 : 1 + l;
}

}  // namespace cagebake
