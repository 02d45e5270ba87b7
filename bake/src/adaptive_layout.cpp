// The adaptive layout: boundary cells, refined sets per level, leaves (adaptive_layout.h).
#include "adaptive_layout.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cagebake::harmonic {
namespace {

using Keys = std::vector<std::uint64_t>;

// Keys are plain integers, so an unstable parallel sort still gives one result.
void sortUnique(Keys& keys) {
  tbb::parallel_sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
}

// Runs body(z, out) for z in [0, count) in parallel and concatenates the outputs in z order.
template <class Body>
Keys collectBySlab(std::int32_t count, const Body& body) {
  std::vector<Keys> slabs(static_cast<std::size_t>(std::max(count, 0)));
  tbb::parallel_for(std::int32_t(0), count, [&](std::int32_t z) { body(z, slabs[std::size_t(z)]); });
  std::size_t total = 0;
  for (const Keys& s : slabs) total += s.size();
  Keys out;
  out.reserve(total);
  for (const Keys& s : slabs) out.insert(out.end(), s.begin(), s.end());
  return out;
}

struct ClassView {
  ClassLookup classes;
  std::array<std::int32_t, 3> dims;
  SampleClass at(std::int64_t i, std::int64_t j, std::int64_t k) const { return classes.at(i, j, k); }
  bool unknown(std::int64_t i, std::int64_t j, std::int64_t k) const { return at(i, j, k) == SampleClass::Unknown; }
};

// Sparse classes: boundary cells have corners of two classes, hence a crossing on an edge, hence
// a corner in a surface block; so only the cells with a corner in one are scanned.
Keys scanBoundaryCellsNearSurface(const ClassView& cv) {
  const BlockClasses& bc = *cv.classes.blocks;
  const auto& d = cv.dims;
  std::vector<std::int64_t> surface;
  for (std::int64_t b = 0; b < bc.blockCount(); ++b)
    if (bc.table[std::size_t(b)] >= 0) surface.push_back(b);
  std::vector<Keys> found(surface.size());
  tbb::parallel_for(std::size_t(0), surface.size(), [&](std::size_t n) {
    const std::int64_t b = surface[n];
    const std::int64_t bx = b % bc.blocks[0], by = (b / bc.blocks[0]) % bc.blocks[1], bz = b / (std::int64_t(bc.blocks[0]) * bc.blocks[1]);
    const std::int64_t lo[3] = {kClassBlockSide * bx - 1, kClassBlockSide * by - 1, kClassBlockSide * bz - 1};
    for (std::int64_t k = std::max<std::int64_t>(lo[2], 0); k < std::min<std::int64_t>(lo[2] + kClassBlockSide + 1, d[2] - 1); ++k)
      for (std::int64_t j = std::max<std::int64_t>(lo[1], 0); j < std::min<std::int64_t>(lo[1] + kClassBlockSide + 1, d[1] - 1); ++j)
        for (std::int64_t i = std::max<std::int64_t>(lo[0], 0); i < std::min<std::int64_t>(lo[0] + kClassBlockSide + 1, d[0] - 1); ++i) {
          bool u = false, o = false;
          for (int c = 0; c < 8; ++c) {
            const bool isU = cv.unknown(i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2));
            u |= isU;
            o |= !isU;
          }
          if (u && o) found[n].push_back(packKey(i, j, k));
        }
  });
  Keys out;
  for (const Keys& f : found) out.insert(out.end(), f.begin(), f.end());
  sortUnique(out);
  return out;
}

// Fine cells that are active (wantBoundary false) or boundary cells (true), sorted.
Keys scanFineCells(const ClassView& cv, bool wantBoundary) {
  const auto& d = cv.dims;
  return collectBySlab(d[2] - 1, [&](std::int32_t k, Keys& out) {
    std::vector<std::uint8_t> anyUnknown(static_cast<std::size_t>(d[0])), anyOther(static_cast<std::size_t>(d[0]));
    for (std::int32_t j = 0; j + 1 < d[1]; ++j) {
      for (std::int32_t i = 0; i < d[0]; ++i) {
        std::uint8_t u = 0, o = 0;
        for (int c = 0; c < 4; ++c) {
          const bool isU = cv.unknown(i, j + (c & 1), k + (c >> 1));
          u |= isU;
          o |= !isU;
        }
        anyUnknown[std::size_t(i)] = u;
        anyOther[std::size_t(i)] = o;
      }
      for (std::int32_t i = 0; i + 1 < d[0]; ++i) {
        const bool active = anyUnknown[std::size_t(i)] | anyUnknown[std::size_t(i) + 1];
        const bool other = anyOther[std::size_t(i)] | anyOther[std::size_t(i) + 1];
        if (active && (!wantBoundary || other)) out.push_back(packKey(i, j, k));
      }
    }
  });
}

// Boundary cells: active cells with a non-Unknown corner, plus the 4 cells around every cut
// segment between two Unknown samples.
Keys boundaryCells(const SystemInputView& in, const ClassView& cv) {
  Keys s = cv.classes.blocks ? scanBoundaryCellsNearSurface(cv) : scanFineCells(cv, true);
  const std::int64_t nx = in.dims[0], ny = in.dims[1], nz = in.dims[2];
  const std::int64_t sampleCount = nx * ny * nz;
  for (const Cut& cut : *in.cuts) {
    if (cut.sample < 0 || cut.sample >= sampleCount || cut.direction < 0 || cut.direction >= kDirections) continue;
    const auto [x, y, z] = SampleIndex(nx, ny, nz).ijk(cut.sample);
    const int axis = cut.direction >> 1;
    std::array<std::int64_t, 3> p{x, y, z};
    std::array<std::int64_t, 3> q = p;
    q[std::size_t(axis)] += (cut.direction & 1) ? 1 : -1;
    if (!cv.unknown(p[0], p[1], p[2]) || !cv.unknown(q[0], q[1], q[2])) continue;  // already a boundary cell
    std::array<std::int64_t, 3> lo{std::min(p[0], q[0]), std::min(p[1], q[1]), std::min(p[2], q[2])};
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    for (int c = 0; c < 4; ++c) {
      std::array<std::int64_t, 3> cell = lo;
      cell[std::size_t(a1)] -= (c & 1);
      cell[std::size_t(a2)] -= (c >> 1);
      if (cell[0] < 0 || cell[1] < 0 || cell[2] < 0 || cell[0] + 1 >= nx || cell[1] + 1 >= ny || cell[2] + 1 >= nz)
        continue;
      s.push_back(packKey(cell[0], cell[1], cell[2]));
    }
  }
  sortUnique(s);
  return s;
}

// Chebyshev dilation by r cells (separable, one axis at a time), clipped to the extent.
Keys dilate(Keys keys, std::int32_t r, const std::array<std::int32_t, 3>& extent) {
  if (r <= 0) return keys;
  for (int axis = 0; axis < 3; ++axis) {
    Keys out;
    out.reserve(keys.size() * std::size_t(2 * r + 1));
    for (std::uint64_t k : keys) {
      std::array<std::int64_t, 3> p{keyX(k), keyY(k), keyZ(k)};
      const std::int64_t c = p[std::size_t(axis)];
      for (std::int64_t v = std::max<std::int64_t>(0, c - r); v <= std::min<std::int64_t>(extent[std::size_t(axis)] - 1, c + r); ++v) {
        p[std::size_t(axis)] = v;
        out.push_back(packKey(p[0], p[1], p[2]));
      }
    }
    sortUnique(out);
    keys.swap(out);
  }
  return keys;
}

// Level-l cells holding the given fine cells (coarsening by `shift` levels).
Keys coarsen(const Keys& keys, int shift) {
  Keys out;
  out.reserve(keys.size());
  for (std::uint64_t k : keys) out.push_back(packKey(keyX(k) >> shift, keyY(k) >> shift, keyZ(k) >> shift));
  sortUnique(out);
  return out;
}

// The level-(l+1) cells touching a cell of `keys` (level l): per axis x -> {(x-1) >> 1, (x+1) >> 1}.
Keys parentsOfDilated(const Keys& keys, const std::array<std::int32_t, 3>& parentExtent) {
  Keys out;
  out.reserve(keys.size() * 8);
  for (std::uint64_t k : keys) {
    const std::int64_t p[3] = {keyX(k), keyY(k), keyZ(k)};
    std::int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max<std::int64_t>(0, (p[a] - 1) >> 1);  // arithmetic shift: floor
      hi[a] = std::min<std::int64_t>(parentExtent[std::size_t(a)] - 1, (p[a] + 1) >> 1);
    }
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
        for (std::int64_t x = lo[0]; x <= hi[0]; ++x) out.push_back(packKey(x, y, z));
  }
  sortUnique(out);
  return out;
}

void appendDemand(Keys& out, const LevelDemand& d, int level, const std::array<std::int32_t, 3>& extent) {
  std::int64_t lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max<std::int64_t>(0, std::int64_t(d.lo[std::size_t(a)]) >> level);
    hi[a] = std::min<std::int64_t>(extent[std::size_t(a)] - 1, std::int64_t(d.hi[std::size_t(a)]) >> level);
  }
  for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
    for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
      for (std::int64_t x = lo[0]; x <= hi[0]; ++x) out.push_back(packKey(x, y, z));
}

// The cells of level `level` inside the demand boxes whose maxLevel is below it, sorted and
// unique: appendDemand's keys after sortUnique. The boxes along a cage's edges overlap many
// times over (every edge of the Ogre at 128: ~0.6 s of keys to sort), so they are marked in a
// bit mask of the level's extent when that is small (level >= 1: extent / 2^level per axis;
// at most kDemandMaskBits bits), and only the marked cells become keys.
constexpr std::int64_t kDemandMaskBits = std::int64_t(1) << 28;  // 32 MiB

Keys demandCells(const std::vector<LevelDemand>& demand, int level, const std::array<std::int32_t, 3>& extent) {
  Keys keys;
  const std::int64_t nx = extent[0], ny = extent[1], nz = extent[2];
  const std::int64_t words = (nx + 63) / 64;
  if (words * 64 * ny * nz > kDemandMaskBits) {
    for (const LevelDemand& d : demand)
      if (d.maxLevel < level) appendDemand(keys, d, level, extent);
    sortUnique(keys);
    return keys;
  }
  std::vector<std::uint64_t> mask;  // row (y, z): words [(y + ny z) words, +words)
  for (const LevelDemand& d : demand) {
    if (d.maxLevel >= level) continue;
    std::int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max<std::int64_t>(0, std::int64_t(d.lo[std::size_t(a)]) >> level);
      hi[a] = std::min<std::int64_t>(extent[std::size_t(a)] - 1, std::int64_t(d.hi[std::size_t(a)]) >> level);
    }
    if (lo[0] > hi[0] || lo[1] > hi[1] || lo[2] > hi[2]) continue;
    if (mask.empty()) mask.assign(std::size_t(words * ny * nz), 0);
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y) {
        std::uint64_t* row = mask.data() + (y + ny * z) * words;
        for (std::int64_t x = lo[0]; x <= hi[0]; ++x) row[x >> 6] |= std::uint64_t(1) << (x & 63);
      }
  }
  if (mask.empty()) return keys;
  return collectBySlab(std::int32_t(nz), [&](std::int32_t z, Keys& out) {
    for (std::int64_t y = 0; y < ny; ++y) {
      const std::uint64_t* row = mask.data() + (y + ny * z) * words;
      for (std::int64_t w = 0; w < words; ++w)
        for (std::uint64_t bits = row[w]; bits != 0; bits &= bits - 1)
          out.push_back(packKey(64 * w + __builtin_ctzll(bits), y, z));
    }
  });
}

Keys merged(const Keys& a, const Keys& b) {
  Keys out;
  out.reserve(a.size() + b.size());
  std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

// An unrefined cell of level >= 1 holds no boundary cell, so its fine cells are all active or all
// inactive: one corner decides (both extreme corners are checked, which also keeps it in the box).
bool coarseLeafActive(const ClassView& cv, std::uint64_t key, int level) {
  const std::int64_t x = std::int64_t(keyX(key)) << level, y = std::int64_t(keyY(key)) << level,
                     z = std::int64_t(keyZ(key)) << level, s = std::int64_t(1) << level;
  return cv.unknown(x, y, z) && cv.unknown(x + s, y + s, z + s);
}

bool fineCellActive(const ClassView& cv, std::uint64_t key) {
  const std::int64_t x = keyX(key), y = keyY(key), z = keyZ(key);
  if (x + 1 >= cv.dims[0] || y + 1 >= cv.dims[1] || z + 1 >= cv.dims[2]) return false;
  for (int c = 0; c < 8; ++c)
    if (cv.unknown(x + (c & 1), y + ((c >> 1) & 1), z + (c >> 2))) return true;
  return false;
}

Keys childrenOf(const Keys& parents, const std::array<std::int32_t, 3>& extent) {
  Keys out;
  out.reserve(parents.size() * 8);
  for (std::uint64_t k : parents) {
    const std::int64_t x = std::int64_t(keyX(k)) * 2, y = std::int64_t(keyY(k)) * 2, z = std::int64_t(keyZ(k)) * 2;
    for (int c = 0; c < 8; ++c) {
      const std::int64_t cx = x + (c & 1), cy = y + ((c >> 1) & 1), cz = z + (c >> 2);
      if (cx < extent[0] && cy < extent[1] && cz < extent[2]) out.push_back(packKey(cx, cy, cz));
    }
  }
  sortUnique(out);
  return out;
}

void validate(const SystemInputView& in, const AdaptiveLayoutOptions& o) {
  if (in.dims[0] <= 1 || in.dims[1] <= 1 || in.dims[2] <= 1) throw std::invalid_argument("buildAdaptiveLayout: the grid has no cells");
  if (o.maxLevels < 1 || o.maxLevels > 16)
    throw std::invalid_argument("buildAdaptiveLayout: maxLevels " + std::to_string(o.maxLevels) + " outside [1, 16]");
  if (o.bandWidth < 1) throw std::invalid_argument("buildAdaptiveLayout: bandWidth must be >= 1");
  if (o.levelWidth < 0) throw std::invalid_argument("buildAdaptiveLayout: levelWidth must be >= 0");
  if (!(o.levelGrowth >= 0.0 && o.levelGrowth <= 64.0))
    throw std::invalid_argument("buildAdaptiveLayout: levelGrowth must be in [0, 64]");
  if (o.thinCells < 0 || o.thinCells > 64) throw std::invalid_argument("buildAdaptiveLayout: thinCells must be in [0, 64]");
  const std::int64_t limit = (std::int64_t(1) << kKeyBits) - (std::int64_t(1) << o.maxLevels) - 2;
  if (in.dims[0] >= limit || in.dims[1] >= limit || in.dims[2] >= limit)
    throw std::invalid_argument("buildAdaptiveLayout: grid too large for 21-bit keys");
  for (const LevelDemand& d : o.demand)
    for (int a = 0; a < 3; ++a)
      if (d.lo[std::size_t(a)] > d.hi[std::size_t(a)] || d.maxLevel < 0)
        throw std::invalid_argument("buildAdaptiveLayout: demand box with lo > hi or a negative maxLevel");
}

// Rule (f)'s chords: per axis, the boundary keys re-packed with that axis as the fastest
// coordinate and sorted, so that each line along the axis is a contiguous run of keys; two
// consecutive boundary cells of a line more than one cell apart bound a run of non-boundary cells,
// all active (the interior) or all inactive (the exterior; an active cell never shares a face with
// an inactive one unless one of them is a boundary cell), which the cell after the first tells.
std::vector<AxisChord> chordsOf(const Keys& boundary, const ClassView& cv, std::int64_t maxLength) {
  std::vector<AxisChord> out;
  for (int axis = 0; axis < 3; ++axis) {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    Keys line;
    line.reserve(boundary.size());
    for (std::uint64_t k : boundary) {
      const std::int64_t p[3] = {keyX(k), keyY(k), keyZ(k)};
      line.push_back(packKey(p[axis], p[a1], p[a2]));
    }
    tbb::parallel_sort(line.begin(), line.end());
    for (std::size_t n = 0; n + 1 < line.size(); ++n) {
      const std::uint64_t a = line[n], b = line[n + 1];
      if ((a >> kKeyBits) != (b >> kKeyBits)) continue;  // another line
      const std::int64_t gap = std::int64_t(keyX(b)) - keyX(a) - 1;
      if (gap < 1 || gap >= maxLength) continue;
      std::int64_t p[3];
      p[axis] = keyX(a) + 1, p[a1] = keyY(a), p[a2] = keyZ(a);
      const std::uint64_t start = packKey(p[0], p[1], p[2]);
      if (!fineCellActive(cv, start)) continue;  // a run across the exterior
      out.push_back({start, std::int32_t(gap), std::int8_t(axis)});
    }
  }
  return out;
}

// thin_l of rule (f) for l in [1, levels): the level-l cells holding a fine cell of a chord
// shorter than thinCells 2^l (each chord crosses at most thinCells + 1 of them).
std::vector<Keys> thinCellsPerLevel(const Keys& boundary, const ClassView& cv, int thinCells, int levels) {
  std::vector<Keys> thin(static_cast<std::size_t>(levels));
  if (thinCells <= 0 || levels < 2) return thin;
  for (const AxisChord& c : chordsOf(boundary, cv, std::int64_t(thinCells) << (levels - 1))) {
    const std::int64_t p[3] = {keyX(c.start), keyY(c.start), keyZ(c.start)};
    for (int l = 1; l < levels; ++l) {
      if (c.length >= (std::int64_t(thinCells) << l)) continue;
      std::int64_t q[3] = {p[0] >> l, p[1] >> l, p[2] >> l};
      const std::int64_t last = (p[c.axis] + c.length - 1) >> l;
      for (std::int64_t v = p[c.axis] >> l; v <= last; ++v) {
        q[c.axis] = v;
        thin[std::size_t(l)].push_back(packKey(q[0], q[1], q[2]));
      }
    }
  }
  for (Keys& t : thin) sortUnique(t);
  return thin;
}

}  // namespace

std::vector<AxisChord> interiorChords(const SystemInputView& in, std::int64_t maxLength) {
  const ClassView cv{in.classes, in.dims};
  return chordsOf(boundaryCells(in, cv), cv, maxLength);
}

std::int64_t SparseCells::find(std::int64_t x, std::int64_t y, std::int64_t z) const {
  if (keys.empty() || x < 0 || y < 0 || z < 0 || x >= extent[0] || y >= extent[1] || z >= extent[2]) return -1;
  const std::int64_t row = y + std::int64_t(extent[1]) * z;
  const auto first = keys.begin() + rowStart[std::size_t(row)];
  const auto last = keys.begin() + rowStart[std::size_t(row) + 1];
  const std::uint64_t key = packKey(x, y, z);
  const auto it = std::lower_bound(first, last, key);
  return it != last && *it == key ? std::int64_t(it - keys.begin()) : -1;
}

SparseCells SparseCells::fromSortedKeys(std::array<std::int32_t, 3> extent, std::vector<std::uint64_t> keys) {
  SparseCells s;
  s.extent = extent;
  const std::int64_t rows = std::int64_t(extent[1]) * extent[2];
  s.rowStart.assign(std::size_t(rows) + 1, 0);
  for (std::size_t n = 0; n < keys.size(); ++n) {
    const std::uint64_t k = keys[n];
    if ((n > 0 && keys[n - 1] >= k) || keyX(k) >= extent[0] || keyY(k) >= extent[1] || keyZ(k) >= extent[2])
      throw std::invalid_argument("SparseCells: keys not sorted, not unique or outside the extent");
    ++s.rowStart[std::size_t(keyY(k) + std::int64_t(extent[1]) * keyZ(k)) + 1];
  }
  for (std::int64_t r = 0; r < rows; ++r) s.rowStart[std::size_t(r) + 1] += s.rowStart[std::size_t(r)];
  s.keys = std::move(keys);
  return s;
}

std::array<std::int32_t, 3> levelExtent(const std::array<std::int32_t, 3>& dims, int level) {
  std::array<std::int32_t, 3> e{};
  for (int a = 0; a < 3; ++a) e[std::size_t(a)] = ((dims[std::size_t(a)] - 1) >> level) + 2;
  return e;
}

std::int64_t AdaptiveLayout::leafCount() const {
  std::int64_t n = 0;
  for (const SparseCells& l : leaves) n += l.size();
  return n;
}

AdaptiveLayout buildAdaptiveLayout(const LaplaceSystemInput& in, const AdaptiveLayoutOptions& o) {
  SystemInputView view;
  try {
    view = SystemInputView::of(in);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("buildAdaptiveLayout: ") + e.what());
  }
  return buildAdaptiveLayout(view, o);
}

AdaptiveLayout buildAdaptiveLayout(const SystemInputView& in, const AdaptiveLayoutOptions& o) {
  validate(in, o);
  AdaptiveLayout layout;
  layout.dims = in.dims;
  const ClassView cv{in.classes, layout.dims};
  const int levels = o.maxLevels;
  layout.leaves.resize(std::size_t(levels));
  if (levels == 1) {
    layout.leaves[0] = SparseCells::fromSortedKeys(levelExtent(layout.dims, 0), scanFineCells(cv, false));
    layout.boundaryCells = std::int64_t(boundaryCells(in, cv).size());
    return layout;
  }
  const Keys boundary = boundaryCells(in, cv);
  layout.boundaryCells = std::int64_t(boundary.size());

  // Refined sets, bottom-up (refined[l] for l >= 1).
  std::vector<Keys> refined(static_cast<std::size_t>(levels));
  const std::vector<Keys> thin = thinCellsPerLevel(boundary, cv, o.thinCells, levels);
  std::int64_t t = o.bandWidth;
  for (int l = 1; l < levels; ++l) {
    const auto extent = levelExtent(layout.dims, l);
    const std::int64_t cell = std::int64_t(1) << l;
    Keys r = dilate(coarsen(boundary, l), std::int32_t((t + cell - 1) / cell), extent);
    if (l >= 2) r = merged(r, parentsOfDilated(refined[std::size_t(l) - 1], extent));
    const Keys demand = demandCells(o.demand, l, extent);
    refined[std::size_t(l)] = merged(merged(r, demand), thin[std::size_t(l)]);
    t = std::max(t + (std::int64_t(o.levelWidth) << l), std::int64_t(std::ceil(o.levelGrowth * double(t))));
  }

  // Leaves, top-down: the top level's unrefined active cells, then the unrefined active children
  // of each refined set.
  const int top = levels - 1;
  {
    const auto extent = levelExtent(layout.dims, top);
    const SparseCells topRefined = SparseCells::fromSortedKeys(extent, refined[std::size_t(top)]);
    Keys leaves = collectBySlab(extent[2], [&](std::int32_t z, Keys& out) {
      for (std::int32_t y = 0; y < extent[1]; ++y)
        for (std::int32_t x = 0; x < extent[0]; ++x) {
          const std::uint64_t key = packKey(x, y, z);
          if (!topRefined.contains(x, y, z) && coarseLeafActive(cv, key, top)) out.push_back(key);
        }
    });
    layout.leaves[std::size_t(top)] = SparseCells::fromSortedKeys(extent, std::move(leaves));
  }
  for (int l = top - 1; l >= 0; --l) {
    const auto extent = levelExtent(layout.dims, l);
    Keys candidates = childrenOf(refined[std::size_t(l) + 1], extent);
    Keys unrefined;
    if (l >= 1) {
      unrefined.reserve(candidates.size());
      std::set_difference(candidates.begin(), candidates.end(), refined[std::size_t(l)].begin(),
                          refined[std::size_t(l)].end(), std::back_inserter(unrefined));
    } else {
      unrefined.swap(candidates);
    }
    std::vector<std::uint8_t> keep(unrefined.size());
    tbb::parallel_for(std::size_t(0), unrefined.size(), [&](std::size_t n) {
      keep[n] = l >= 1 ? coarseLeafActive(cv, unrefined[n], l) : fineCellActive(cv, unrefined[n]);
    });
    Keys leaves;
    leaves.reserve(unrefined.size());
    for (std::size_t n = 0; n < unrefined.size(); ++n)
      if (keep[n]) leaves.push_back(unrefined[n]);
    layout.leaves[std::size_t(l)] = SparseCells::fromSortedKeys(extent, std::move(leaves));
    refined[std::size_t(l) + 1] = Keys();  // no longer needed
  }
  return layout;
}

std::vector<LevelDemand> gradedSegmentDemand(const std::vector<std::array<std::array<double, 3>, 2>>& segments,
                                             double c, double mu, int maxLevels) {
  if (!(c > 0.0)) throw std::invalid_argument("gradedSegmentDemand: c must be > 0");
  if (!(mu >= 0.0 && mu < 1.0)) throw std::invalid_argument("gradedSegmentDemand: mu must be in [0, 1)");
  std::vector<LevelDemand> out;
  for (int l = 0; l + 1 < maxLevels; ++l) {
    const double radius = c * std::pow(2.0, double(l + 1) / (1.0 - mu));  // level l+1 needs r >= radius
    for (const auto& s : segments) {
      double length = 0.0;
      for (int a = 0; a < 3; ++a) length += (s[1][std::size_t(a)] - s[0][std::size_t(a)]) * (s[1][std::size_t(a)] - s[0][std::size_t(a)]);
      length = std::sqrt(length);
      const int steps = std::max(1, int(std::ceil(length / radius)));
      const double half = radius + 0.5 * length / steps;
      for (int k = 0; k <= steps; ++k) {
        LevelDemand d;
        d.maxLevel = l;
        for (int a = 0; a < 3; ++a) {
          const double p = s[0][std::size_t(a)] + (s[1][std::size_t(a)] - s[0][std::size_t(a)]) * double(k) / steps;
          d.lo[std::size_t(a)] = std::int32_t(std::max(0.0, std::floor(p - half)));
          d.hi[std::size_t(a)] = std::int32_t(std::max(0.0, std::ceil(p + half)));
        }
        out.push_back(d);
      }
    }
  }
  return out;
}

int leafLevelOfFineCell(const AdaptiveLayout& layout, std::int64_t i, std::int64_t j, std::int64_t k) {
  if (i < 0 || j < 0 || k < 0) return -1;
  for (int l = 0; l < layout.levels(); ++l)
    if (layout.leaves[std::size_t(l)].contains(i >> l, j >> l, k >> l)) return l;
  return -1;
}

std::int64_t countBalanceViolations(const AdaptiveLayout& layout) {
  std::int64_t violations = 0;
  for (int l = 0; l < layout.levels(); ++l) {
    const std::int64_t s = std::int64_t(1) << l;
    for (std::uint64_t key : layout.leaves[std::size_t(l)].keys) {
      const std::int64_t x0 = std::int64_t(keyX(key)) * s, y0 = std::int64_t(keyY(key)) * s, z0 = std::int64_t(keyZ(key)) * s;
      bool bad = false;
      // The fine cells of the one-cell shell around the leaf.
      for (std::int64_t z = z0 - 1; z <= z0 + s && !bad; ++z)
        for (std::int64_t y = y0 - 1; y <= y0 + s && !bad; ++y)
          for (std::int64_t x = x0 - 1; x <= x0 + s && !bad; ++x) {
            const bool inside = x >= x0 && x < x0 + s && y >= y0 && y < y0 + s && z >= z0 && z < z0 + s;
            if (inside) {
              x = x0 + s - 1;  // skip the interior of this row
              continue;
            }
            const int other = leafLevelOfFineCell(layout, x, y, z);
            if (other >= 0 && std::abs(other - l) > 1) bad = true;
          }
      violations += bad;
    }
  }
  return violations;
}

}  // namespace cagebake::harmonic
