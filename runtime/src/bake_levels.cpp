// The runtime rule over an adaptive bake's levels (bake_levels.h).
#include "cagebake/runtime/bake_levels.h"

#include <cmath>

#include "cagebake/runtime/harmonic_bake_file.h"
#include "surface_blend.h"

namespace cagebake {
namespace {

// The rows and normalised t_c of the corners of the cell holding index position u (units of
// the level's spacing) with t_c > 0, when every one of them is stored; else 0 corners.
struct Corners {
  int n = 0;
  std::int64_t rows[8];
  double t[8];
  double present = 0.0;  // sum of the t_c before normalising (1 to rounding)
};

template <class RowAt>
bool storedCorners(const double u[3], const std::array<std::int32_t, 3>& dims, const RowAt& rowAt, Corners& out) {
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

void indexPosition(const BakeGridLayout& L, const Vec3& x, double u[3]) {
  u[0] = (x.x - L.origin.x) / L.voxelSize;
  u[1] = (x.y - L.origin.y) / L.voxelSize;
  u[2] = (x.z - L.origin.z) / L.voxelSize;
}

// Level 0: every t_c > 0 corner a valued sample. A fine block covered by coarse levels only
// (no slot) fails at once: corner (0, 0, 0) always has t_c > 0.
bool fineCellStored(const BakeSamples& s, const double u[3], Corners& c) {
  for (int a = 0; a < 3; ++a)
    if (!(u[a] > -1.0 && u[a] < double(s.layout.dims[std::size_t(a)]))) return false;
  if (s.slotOf(std::int32_t(std::floor(u[0])), std::int32_t(std::floor(u[1])), std::int32_t(std::floor(u[2]))) < 0)
    return false;
  return storedCorners(u, s.layout.dims, [&s](std::int32_t i, std::int32_t j, std::int32_t k) { return s.rowAt(i, j, k); }, c);
}

// The first coarse level (finest first) whose cell at u has every needed corner stored: its
// index in coarseLevels, or -1.
int coarseLevelAt(const BakeSamples& s, const double u[3], Corners& c) {
  for (std::size_t l = 0; l < s.coarseLevels.size(); ++l) {
    const BakeLevel& level = s.coarseLevels[l];
    const double scale = std::ldexp(1.0, -level.level);  // exact: a power of two
    const double uk[3] = {u[0] * scale, u[1] * scale, u[2] * scale};
    if (storedCorners(uk, level.dims, [&level](std::int32_t i, std::int32_t j, std::int32_t k) { return level.rowAt(i, j, k); }, c))
      return int(l);
  }
  return -1;
}

}  // namespace

int bakeSampleLevel(const BakeSamples& s, const Vec3& x) {
  double u[3];
  indexPosition(s.layout, x, u);
  Corners c;
  if (fineCellStored(s, u, c)) return 0;
  const int l = coarseLevelAt(s, u, c);
  return l < 0 ? -1 : s.coarseLevels[std::size_t(l)].level;
}

double addBakeWeights(const BakeSamples& s, const Vec3& x, double coef, double* acc, int* levelUsed) {
  if (levelUsed) *levelUsed = -1;
  if (s.coarseLevels.empty()) {  // version 1: unchanged
    const double present = detail::addTrilinearWeights(s, x, coef, acc);
    if (levelUsed && present >= 1.0 - 1e-9) *levelUsed = 0;
    return present;
  }
  double u[3];
  indexPosition(s.layout, x, u);
  Corners c;
  const float* (*rowOf)(const void*, std::int64_t) = nullptr;
  const void* table = nullptr;
  std::size_t V = s.vertexCount;
  int level = 0;
  if (fineCellStored(s, u, c)) {
    // The same arithmetic as detail::addTrilinearWeights (same t_c, same order): bitwise the
    // version-1 result on a level-0 cell.
    table = &s;
    rowOf = [](const void* t, std::int64_t row) { return static_cast<const BakeSamples*>(t)->weights(row); };
  } else {
    const int l = coarseLevelAt(s, u, c);
    if (l < 0) return detail::addTrilinearWeights(s, x, coef, acc);  // level 0's valued corners, as version 1
    const BakeLevel& coarse = s.coarseLevels[std::size_t(l)];
    table = &coarse;
    rowOf = [](const void* t, std::int64_t row) { return static_cast<const BakeLevel*>(t)->weights(row); };
    V = coarse.vertexCount;
    level = coarse.level;
  }
  for (int k = 0; k < c.n; ++k) {
    const double w = coef * c.t[k];
    const float* row = rowOf(table, c.rows[k]);
    for (std::size_t i = 0; i < V; ++i) acc[i] += w * double(row[i]);
  }
  if (levelUsed) *levelUsed = level;
  return c.present;
}

}  // namespace cagebake
