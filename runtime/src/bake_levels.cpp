// The runtime rule over an adaptive bake's levels (bake_levels.h).
#include "cagebake/runtime/bake_levels.h"

#include <cmath>

#include "cagebake/runtime/harmonic_bake_file.h"
#include "cagebake/runtime/level_corners.h"
#include "surface_blend.h"

namespace cagebake {
namespace {

void indexPosition(const BakeGridLayout& L, const Vec3& x, double u[3]) {
  u[0] = (x.x - L.origin.x) / L.voxelSize;
  u[1] = (x.y - L.origin.y) / L.voxelSize;
  u[2] = (x.z - L.origin.z) / L.voxelSize;
}

// The runtime rule's cell at u (level_corners.h): 0 for level 0, 1 + l for coarseLevels[l], -1.
// A fine block covered by coarse levels only (no slot) fails level 0 at its first corner.
int levelAt(const BakeSamples& s, const double u[3], LevelCorners& c) {
  return levelCorners(u, s, s.layout.dims, s.coarseLevels, c);
}

}  // namespace

int bakeSampleLevel(const BakeSamples& s, const Vec3& x) {
  double u[3];
  indexPosition(s.layout, x, u);
  LevelCorners c;
  const int l = levelAt(s, u, c);
  return l <= 0 ? l : s.coarseLevels[std::size_t(l - 1)].level;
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
  LevelCorners c;
  const float* (*rowOf)(const void*, std::int64_t) = nullptr;
  const void* table = nullptr;
  std::size_t V = s.vertexCount;
  int level = 0;
  const int l = levelAt(s, u, c);
  if (l < 0) return detail::addTrilinearWeights(s, x, coef, acc);  // level 0's valued corners, as version 1
  if (l == 0) {
    // The same arithmetic as detail::addTrilinearWeights (same t_c, same order): bitwise the
    // version-1 result on a level-0 cell.
    table = &s;
    rowOf = [](const void* t, std::int64_t row) { return static_cast<const BakeSamples*>(t)->weights(row); };
  } else {
    const BakeLevel& coarse = s.coarseLevels[std::size_t(l - 1)];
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
