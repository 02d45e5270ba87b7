// Multigrid levels of an adaptive layout and their prolongations (composite_prolongation.h).
#include "composite_prolongation.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "octree_nodes.h"

namespace cagebake::harmonic {
namespace {

using Keys = std::vector<std::uint64_t>;
constexpr std::size_t kRowBlock = 2048;

// The MG level k+1 leaf whose closure holds fine point p: found[level], cell in level units.
bool findLeaf(const std::vector<SparseCells>& leaves, int firstLevel, const std::int64_t p[3], int& level,
              std::int64_t cell[3]) {
  for (int l = firstLevel; l < int(leaves.size()); ++l) {
    if (leaves[std::size_t(l)].size() == 0) continue;
    const std::int64_t mask = (std::int64_t(1) << l) - 1;
    for (int c = 0; c < 8; ++c) {
      bool skip = false;
      std::int64_t q[3];
      for (int a = 0; a < 3; ++a) {
        const int bit = (c >> a) & 1;
        if (bit && (p[a] & mask) != 0) skip = true;
        q[a] = (p[a] >> l) - bit;
      }
      if (skip || !leaves[std::size_t(l)].contains(q[0], q[1], q[2])) continue;
      level = l;
      cell[0] = q[0];
      cell[1] = q[1];
      cell[2] = q[2];
      return true;
    }
  }
  return false;
}

// Row of P at fine point p: (coarse node, weight) sorted by node, merged.
void interpolationRow(const std::vector<SparseCells>& leaves, const OctreeNodes& coarse, int firstLevel,
                      std::uint64_t key, std::vector<std::pair<std::int32_t, double>>& row) {
  row.clear();
  const std::int64_t p[3] = {keyX(key), keyY(key), keyZ(key)};
  int l = 0;
  std::int64_t cell[3];
  if (!findLeaf(leaves, firstLevel, p, l, cell))
    throw std::logic_error("buildCompositeProlongations: a fine unknown lies in no coarse leaf");
  const std::int64_t s = std::int64_t(1) << l;
  double t[3];
  for (int a = 0; a < 3; ++a) t[a] = double(p[a] - cell[a] * s) / double(s);  // dyadic: exact
  for (int c = 0; c < 8; ++c) {
    double w = 1.0;
    std::int64_t q[3];
    for (int a = 0; a < 3; ++a) {
      const int bit = (c >> a) & 1;
      w *= bit ? t[a] : 1.0 - t[a];
      q[a] = (cell[a] + bit) * s;
    }
    if (w == 0.0) continue;
    const std::int32_t v = coarse.find(q[0], q[1], q[2]);
    if (v < 0) throw std::logic_error("buildCompositeProlongations: a coarse leaf corner is not a node");
    const std::int32_t h = coarse.hangingOf[std::size_t(v)];
    if (h < 0) {
      row.push_back({v, w});
      continue;
    }
    for (std::int64_t e = coarse.constraintStart[std::size_t(h)]; e < coarse.constraintStart[std::size_t(h) + 1]; ++e)
      row.push_back({coarse.constraintNode[std::size_t(e)], w * coarse.constraintWeight[std::size_t(e)]});
  }
  std::sort(row.begin(), row.end());  // dyadic weights: sums exact in any order
  std::size_t out = 0;
  for (std::size_t k = 0; k < row.size(); ++k) {
    if (out > 0 && row[out - 1].first == row[k].first) row[out - 1].second += row[k].second;
    else row[out++] = row[k];
  }
  row.resize(out);
}

// Which coarse nodes used by the rows become unknowns. Support: all. IndependentColumns: the
// "inside" ones (at a fine row's position, where P's row is the unit vector of that node, so they
// are independent of everything) and every "outside" node that is the last outside node, in the
// order (column weight sum, node), of some row; so the rows (inside positions, one certifying row
// per kept outside node) x (kept columns) are block lower triangular with a nonzero diagonal and
// P has full column rank.
// Rank of each used outside node (not at a fine row's position): by column weight sum, then index.
void rankOutside(const Keys& rows, const OctreeNodes& coarse, const std::vector<std::int32_t>& node,
                 const std::vector<double>& weight, std::vector<std::int32_t>& rank) {
  const std::int32_t n = coarse.size();
  std::vector<double> sum(std::size_t(n), -1.0);
  for (std::size_t e = 0; e < node.size(); ++e) sum[std::size_t(node[e])] = 0.0;
  for (std::size_t e = 0; e < node.size(); ++e) sum[std::size_t(node[e])] += weight[e];
  std::vector<std::int32_t> outside;
  for (std::int32_t v = 0; v < n; ++v)
    if (sum[std::size_t(v)] >= 0.0 && !std::binary_search(rows.begin(), rows.end(), coarse.nodes.keys[std::size_t(v)]))
      outside.push_back(v);
  std::sort(outside.begin(), outside.end(), [&](std::int32_t a, std::int32_t b) {
    return sum[std::size_t(a)] != sum[std::size_t(b)] ? sum[std::size_t(a)] < sum[std::size_t(b)] : a < b;
  });
  rank.assign(std::size_t(n), -1);
  for (std::size_t r = 0; r < outside.size(); ++r) rank[std::size_t(outside[r])] = std::int32_t(r);
}

std::vector<std::uint8_t> keptColumns(const Keys& rows, const OctreeNodes& coarse, const std::vector<std::int64_t>& rowStart,
                                      const std::vector<std::int32_t>& node, const std::vector<double>& weight,
                                      CoarseUnknowns policy) {
  const std::int32_t n = coarse.size();
  std::vector<std::uint8_t> kept(std::size_t(n), 0);
  for (std::int32_t v : node) kept[std::size_t(v)] = 1;
  if (policy == CoarseUnknowns::Support) return kept;
  std::vector<std::int32_t> rank;
  rankOutside(rows, coarse, node, weight, rank);
  for (std::int32_t v = 0; v < n; ++v)
    if (rank[std::size_t(v)] >= 0) kept[std::size_t(v)] = 0;  // outside: kept only when certified
  for (std::size_t r = 0; r + 1 < rowStart.size(); ++r) {
    std::int32_t last = -1;
    for (std::int64_t e = rowStart[r]; e < rowStart[r + 1]; ++e) {
      const std::int32_t v = node[std::size_t(e)];
      if (rank[std::size_t(v)] >= 0 && (last < 0 || rank[std::size_t(v)] > rank[std::size_t(last)])) last = v;
    }
    if (last >= 0) kept[std::size_t(last)] = 1;
  }
  return kept;
}

// P from the fine unknowns `rows` to the kept regular nodes of `coarse`; fills the coarse unknowns.
CsrMatrix prolongation(const Keys& rows, const std::vector<SparseCells>& leaves, const OctreeNodes& coarse,
                       int firstLevel, CoarseUnknowns policy, Keys& coarseUnknowns, std::int64_t& droppedEntries) {
  const std::size_t n = rows.size();
  const std::size_t blocks = (n + kRowBlock - 1) / kRowBlock;
  struct Block {
    std::vector<std::int64_t> rowEnd;
    std::vector<std::int32_t> node;
    std::vector<double> weight;
  };
  std::vector<Block> out(blocks);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
    std::vector<std::pair<std::int32_t, double>> row;
    Block& o = out[b];
    for (std::size_t r = b * kRowBlock; r < std::min(n, (b + 1) * kRowBlock); ++r) {
      interpolationRow(leaves, coarse, firstLevel, rows[r], row);
      for (const auto& e : row) {
        o.node.push_back(e.first);
        o.weight.push_back(e.second);
      }
      o.rowEnd.push_back(std::int64_t(o.node.size()));
    }
  });
  std::vector<std::int64_t> rowStart{0};
  std::vector<std::int32_t> node;
  std::vector<double> weight;
  for (const Block& o : out) {
    const std::int64_t base = std::int64_t(node.size());
    node.insert(node.end(), o.node.begin(), o.node.end());
    weight.insert(weight.end(), o.weight.begin(), o.weight.end());
    for (std::int64_t e : o.rowEnd) rowStart.push_back(base + e);
  }
  out.clear();
  const std::vector<std::uint8_t> kept = keptColumns(rows, coarse, rowStart, node, weight, policy);
  std::vector<std::int32_t> column(std::size_t(coarse.size()), -1);
  coarseUnknowns.clear();
  for (std::int32_t v = 0; v < coarse.size(); ++v)
    if (kept[std::size_t(v)]) {
      column[std::size_t(v)] = std::int32_t(coarseUnknowns.size());
      coarseUnknowns.push_back(coarse.nodes.keys[std::size_t(v)]);
    }
  // A dropped node's weight goes to its row's last outside node, which is kept (it is certified
  // by that row): rows keep summing to 1 and the certifying rows stay triangular.
  std::vector<std::int32_t> rank(std::size_t(coarse.size()), -1);
  if (policy == CoarseUnknowns::IndependentColumns) rankOutside(rows, coarse, node, weight, rank);
  CsrMatrix p;
  p.rows = std::int32_t(n);
  p.cols = std::int32_t(coarseUnknowns.size());
  for (std::size_t r = 0; r < n; ++r) {
    double moved = 0.0;
    std::int64_t target = -1;
    for (std::int64_t e = rowStart[r]; e < rowStart[r + 1]; ++e) {
      const std::int32_t v = node[std::size_t(e)];
      if (column[std::size_t(v)] < 0) {
        moved += weight[std::size_t(e)];
        ++droppedEntries;
      }
      if (rank[std::size_t(v)] >= 0 && (target < 0 || rank[std::size_t(v)] > rank[std::size_t(node[std::size_t(target)])]))
        target = e;
    }
    for (std::int64_t e = rowStart[r]; e < rowStart[r + 1]; ++e) {
      const std::int32_t c = column[std::size_t(node[std::size_t(e)])];
      if (c < 0) continue;
      p.column.push_back(c);  // node order = column order: rows stay sorted
      p.value.push_back(e == target ? weight[std::size_t(e)] + moved : weight[std::size_t(e)]);
    }
    p.rowStart.push_back(std::int64_t(p.column.size()));
  }
  return p;
}

}  // namespace

std::vector<SparseCells> mergedLeaves(const AdaptiveLayout& layout, int k) {
  if (k < 0) throw std::invalid_argument("mergedLeaves: negative level");
  const int levels = std::max(layout.levels(), k + 1);
  std::vector<SparseCells> out(static_cast<std::size_t>(levels));
  Keys merged;
  for (int l = 0; l < levels; ++l) {
    const auto extent = levelExtent(layout.dims, l);
    const Keys empty;
    const Keys& keys = l < layout.levels() ? layout.leaves[std::size_t(l)].keys : empty;
    if (l < k) {
      for (std::uint64_t key : keys) merged.push_back(packKey(keyX(key) >> (k - l), keyY(key) >> (k - l), keyZ(key) >> (k - l)));
      out[std::size_t(l)].extent = extent;
      continue;
    }
    if (l == k) {
      merged.insert(merged.end(), keys.begin(), keys.end());
      std::sort(merged.begin(), merged.end());
      merged.erase(std::unique(merged.begin(), merged.end()), merged.end());
      out[std::size_t(l)] = SparseCells::fromSortedKeys(extent, std::move(merged));
      continue;
    }
    out[std::size_t(l)] = SparseCells::fromSortedKeys(extent, keys);
  }
  return out;
}

CompositeProlongations buildCompositeProlongations(const CompositeSystem& system, const AdaptiveLayout& layout,
                                                   int mgLevels, CoarseUnknowns policy) {
  if (system.dims != layout.dims) throw std::invalid_argument("buildCompositeProlongations: system of another layout");
  if (mgLevels < 0) throw std::invalid_argument("buildCompositeProlongations: mgLevels must be >= 0");
  if (mgLevels == 0) mgLevels = layout.levels();
  CompositeProlongations out;
  out.unknownKeys.emplace_back();
  for (std::int32_t v : system.nodeOfUnknown) out.unknownKeys[0].push_back(system.nodes.nodes.keys[std::size_t(v)]);
  for (int k = 0; k + 1 < mgLevels && !out.unknownKeys[std::size_t(k)].empty(); ++k) {
    const std::vector<SparseCells> leaves = mergedLeaves(layout, k + 1);
    const OctreeNodes coarse = buildOctreeNodes(leaves);
    Keys coarseUnknowns;
    std::int64_t dropped = 0;
    out.prolongation.push_back(
        prolongation(out.unknownKeys[std::size_t(k)], leaves, coarse, k + 1, policy, coarseUnknowns, dropped));
    out.unknownKeys.push_back(std::move(coarseUnknowns));
    out.droppedEntries.push_back(dropped);
  }
  return out;
}

CompositeHierarchy buildCompositeHierarchy(const CompositeSystem& system, const AdaptiveLayout& layout, int mgLevels,
                                           CoarseUnknowns policy) {
  CompositeHierarchy h;
  h.matrix = system.matrix;
  h.prolongation = buildCompositeProlongations(system, layout, mgLevels, policy).prolongation;
  return h;
}

}  // namespace cagebake::harmonic
