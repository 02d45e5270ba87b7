// Node table and recursive hanging-node constraints of a balanced layout (octree_nodes.h).
#include "octree_nodes.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace cagebake::harmonic {
namespace {

using Keys = std::vector<std::uint64_t>;

Keys unionSorted(const Keys& a, const Keys& b) {
  Keys out;
  out.reserve(a.size() + b.size());
  std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

// Corners of sorted cell keys: the cells shifted by 0/1 along each axis, merged (linear).
Keys cornersOf(const Keys& cells) {
  Keys k = cells;
  const std::uint64_t steps[3] = {1, std::uint64_t(1) << kKeyBits, std::uint64_t(1) << (2 * kKeyBits)};
  for (int a = 0; a < 3; ++a) {
    Keys shifted(k.size());
    for (std::size_t n = 0; n < k.size(); ++n) shifted[n] = k[n] + steps[a];  // order kept: no carry
    k = unionSorted(k, shifted);
  }
  return k;
}

int highestBit(std::uint16_t mask) {
  int l = -1;
  while (mask) {
    ++l;
    mask >>= 1;
  }
  return l;
}

struct Pending {
  std::int32_t node;
  std::uint8_t kind;
  std::int32_t parents[4];
  int parentCount;
};

// Whether node (fine p, coarsest corner level l) hangs on a level-(l+1) leaf, and on which corners.
bool findHanging(const std::vector<SparseCells>& leaves, const OctreeNodes& t, std::int32_t n, Pending& out) {
  const int l = highestBit(t.cornerLevels[std::size_t(n)]);
  if (l + 1 >= int(leaves.size()) || leaves[std::size_t(l) + 1].size() == 0) return false;
  const std::uint64_t key = t.nodes.keys[std::size_t(n)];
  const std::int64_t p[3] = {keyX(key), keyY(key), keyZ(key)};
  std::int64_t q[3];
  int odd[3], oddCount = 0;
  for (int a = 0; a < 3; ++a) {
    q[a] = p[a] >> l;
    if (q[a] & 1) odd[oddCount++] = a;
  }
  if (oddCount == 0) return false;
  const SparseCells& coarse = leaves[std::size_t(l) + 1];
  // The level-(l+1) cells whose closure holds the node: odd axes fix the cell, even axes give two.
  bool found = false;
  for (int c = 0; c < 8 && !found; ++c) {
    std::int64_t cell[3];
    bool skip = false;
    for (int a = 0; a < 3; ++a) {
      const int bit = (c >> a) & 1;
      if (q[a] & 1) {
        if (bit) skip = true;
        cell[a] = q[a] >> 1;
      } else {
        cell[a] = (q[a] >> 1) - bit;
      }
    }
    if (!skip && coarse.contains(cell[0], cell[1], cell[2])) found = true;
  }
  if (!found) return false;
  if (oddCount == 3)
    throw std::logic_error("buildOctreeNodes: a level-" + std::to_string(l) + " node lies inside a level-" +
                           std::to_string(l + 1) + " leaf (layout not a tiling)");
  const std::int64_t s = std::int64_t(1) << l;
  out.node = n;
  out.kind = std::uint8_t(oddCount);
  out.parentCount = 1 << oddCount;
  for (int c = 0; c < out.parentCount; ++c) {
    std::int64_t r[3] = {p[0], p[1], p[2]};
    for (int o = 0; o < oddCount; ++o) r[odd[o]] += ((c >> o) & 1) ? s : -s;
    const std::int32_t parent = t.find(r[0], r[1], r[2]);
    if (parent < 0)
      throw std::logic_error("buildOctreeNodes: a hanging node's coarse corner is not a node (layout not balanced)");
    out.parents[c] = parent;
  }
  return true;
}

}  // namespace

double leafEdgeWeight(const std::vector<SparseCells>& leaves, int level, std::int64_t x, std::int64_t y, std::int64_t z,
                      int d) {
  const SparseCells& cells = leaves[std::size_t(level)];
  if (cells.size() == 0) return 0.0;
  const int axis = d >> 1;
  std::int64_t base[3] = {x, y, z};
  if (!(d & 1)) base[axis] -= 1;
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  int count = 0;
  for (int c = 0; c < 4; ++c) {
    std::int64_t cell[3] = {base[0], base[1], base[2]};
    cell[a1] -= (c & 1);
    cell[a2] -= (c >> 1);
    count += cells.contains(cell[0], cell[1], cell[2]);
  }
  return double(count << level) * 0.25;
}

std::uint8_t leafCellMask(const SparseCells& cells, std::int64_t x, std::int64_t y, std::int64_t z) {
  std::uint8_t mask = 0;
  if (cells.size() == 0) return 0;
  // One search per (y, z) row: cells x - 1 and x are neighbours in it (the composite assembly's
  // hot path; the same bits as 8 contains calls).
  for (int r = 0; r < 4; ++r) {
    const std::int64_t yy = y - 1 + (r & 1), zz = z - 1 + (r >> 1);
    if (yy < 0 || zz < 0 || yy >= cells.extent[1] || zz >= cells.extent[2]) continue;
    const std::int64_t row = yy + std::int64_t(cells.extent[1]) * zz;
    const auto first = cells.keys.begin() + cells.rowStart[std::size_t(row)];
    const auto last = cells.keys.begin() + cells.rowStart[std::size_t(row) + 1];
    auto it = std::lower_bound(first, last, packKey(std::max<std::int64_t>(x - 1, 0), yy, zz));
    for (int a = 0; a < 2; ++a) {
      const std::int64_t xx = x - 1 + a;
      if (xx < 0 || xx >= cells.extent[0]) continue;
      while (it != last && *it < packKey(xx, yy, zz)) ++it;
      if (it != last && *it == packKey(xx, yy, zz)) mask |= std::uint8_t(1u << (a + 2 * r));
    }
  }
  return mask;
}

OctreeNodes buildOctreeNodes(const std::vector<SparseCells>& leaves) {
  OctreeNodes t;
  const int levels = int(leaves.size());
  if (levels == 0 || levels > 16) throw std::logic_error("buildOctreeNodes: 1 to 16 levels");
  // Corners per level, then merged over levels into fine keys with a level mask.
  std::array<std::int32_t, 3> fineExtent{1, 1, 1};
  t.corners.resize(std::size_t(levels));
  Keys merged;
  std::vector<std::uint16_t> mask;
  for (int l = 0; l < levels; ++l) {
    std::array<std::int32_t, 3> e = leaves[std::size_t(l)].extent;
    for (auto& v : e) v += 1;  // corners reach one past the last cell
    t.corners[std::size_t(l)] = SparseCells::fromSortedKeys(e, cornersOf(leaves[std::size_t(l)].keys));
    for (int a = 0; a < 3; ++a)
      fineExtent[std::size_t(a)] = std::max(fineExtent[std::size_t(a)], ((e[std::size_t(a)] - 1) << l) + 1);
    const Keys& ck = t.corners[std::size_t(l)].keys;
    Keys fine(ck.size());
    for (std::size_t n = 0; n < ck.size(); ++n)
      fine[n] = packKey(std::int64_t(keyX(ck[n])) << l, std::int64_t(keyY(ck[n])) << l, std::int64_t(keyZ(ck[n])) << l);
    Keys out;
    std::vector<std::uint16_t> outMask;
    out.reserve(merged.size() + fine.size());
    outMask.reserve(merged.size() + fine.size());
    std::size_t i = 0, j = 0;
    const std::uint16_t bit = std::uint16_t(1u << l);
    while (i < merged.size() || j < fine.size()) {
      if (j == fine.size() || (i < merged.size() && merged[i] < fine[j])) {
        out.push_back(merged[i]);
        outMask.push_back(mask[i++]);
      } else if (i == merged.size() || fine[j] < merged[i]) {
        out.push_back(fine[j++]);
        outMask.push_back(bit);
      } else {
        out.push_back(merged[i]);
        outMask.push_back(std::uint16_t(mask[i++] | bit));
        ++j;
      }
    }
    merged.swap(out);
    mask.swap(outMask);
  }
  if (merged.size() >= std::size_t(std::numeric_limits<std::int32_t>::max()))
    throw std::logic_error("buildOctreeNodes: more than 2^31 - 1 nodes");
  t.nodes = SparseCells::fromSortedKeys(fineExtent, std::move(merged));
  t.cornerLevels = std::move(mask);
  const std::int32_t nodeCount = t.size();

  t.cornerNode.resize(std::size_t(levels));
  for (int l = 0; l < levels; ++l) {
    const Keys& ck = t.corners[std::size_t(l)].keys;
    auto& out = t.cornerNode[std::size_t(l)];
    out.resize(ck.size());
    tbb::parallel_for(std::size_t(0), ck.size(), [&](std::size_t n) {
      out[n] = t.find(std::int64_t(keyX(ck[n])) << l, std::int64_t(keyY(ck[n])) << l, std::int64_t(keyZ(ck[n])) << l);
    });
  }

  // Hanging nodes (each decided alone), then their constraints from the coarsest level down: a
  // node hanging at level l depends on corners of level l+1 leaves, resolved before it.
  std::vector<Pending> pending(static_cast<std::size_t>(nodeCount));
  std::vector<std::uint8_t> isHanging(std::size_t(nodeCount), 0);
  tbb::parallel_for(std::int32_t(0), nodeCount, [&](std::int32_t n) {
    isHanging[std::size_t(n)] = findHanging(leaves, t, n, pending[std::size_t(n)]);
  });
  t.hangingOf.assign(std::size_t(nodeCount), -1);
  for (std::int32_t n = 0; n < nodeCount; ++n)
    if (isHanging[std::size_t(n)]) {
      t.hangingOf[std::size_t(n)] = std::int32_t(t.hangingNode.size());
      t.hangingNode.push_back(n);
      t.hangingKind.push_back(pending[std::size_t(n)].kind);
    }
  const std::size_t hangingCount = t.hangingNode.size();
  std::vector<std::int64_t> start(hangingCount, 0), count(hangingCount, 0);
  std::vector<std::int32_t> poolNode;
  std::vector<double> poolWeight;
  std::vector<std::pair<std::int32_t, double>> entries;  // one node's, reused
  // Serial: hanging nodes lie only on level interfaces (a surface), and the pool is appended to.
  for (int l = levels - 1; l >= 0; --l) {
    std::vector<std::size_t> atLevel;
    for (std::size_t h = 0; h < hangingCount; ++h)
      if (highestBit(t.cornerLevels[std::size_t(t.hangingNode[h])]) == l) atLevel.push_back(h);
    for (std::size_t h : atLevel) {
      const Pending& p = pending[std::size_t(t.hangingNode[h])];
      const double w = 1.0 / p.parentCount;
      entries.clear();
      for (int c = 0; c < p.parentCount; ++c) {
        const std::int32_t parent = p.parents[c];
        const std::int32_t ph = t.hangingOf[std::size_t(parent)];
        if (ph < 0) {
          entries.push_back({parent, w});
          continue;
        }
        if (count[std::size_t(ph)] == 0) throw std::logic_error("buildOctreeNodes: unresolved hanging parent");
        for (std::int64_t e = start[std::size_t(ph)]; e < start[std::size_t(ph)] + count[std::size_t(ph)]; ++e)
          entries.push_back({poolNode[std::size_t(e)], w * poolWeight[std::size_t(e)]});
      }
      std::sort(entries.begin(), entries.end());  // dyadic weights: sums exact in any order
      start[h] = std::int64_t(poolNode.size());
      for (std::size_t e = 0; e < entries.size(); ++e) {
        if (e > 0 && entries[e].first == entries[e - 1].first) {
          poolWeight.back() += entries[e].second;
          continue;
        }
        poolNode.push_back(entries[e].first);
        poolWeight.push_back(entries[e].second);
      }
      count[h] = std::int64_t(poolNode.size()) - start[h];
    }
  }
  for (std::size_t h = 0; h < hangingCount; ++h) {
    for (std::int64_t e = start[h]; e < start[h] + count[h]; ++e) {
      t.constraintNode.push_back(poolNode[std::size_t(e)]);
      t.constraintWeight.push_back(poolWeight[std::size_t(e)]);
    }
    t.constraintStart.push_back(std::int64_t(t.constraintNode.size()));
  }
  return t;
}

}  // namespace cagebake::harmonic
