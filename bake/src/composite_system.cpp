// Assembly of the composite Laplace system (composite_system.h).
#include "composite_system.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace cagebake::harmonic {
namespace {

constexpr std::int32_t kRowBlock = 2048;

std::string sampleName(std::int64_t s, std::int32_t nx, std::int32_t ny) {
  const auto c = SampleIndex(nx, ny, 1).ijk(s);
  return std::to_string(s) + " (" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " + std::to_string(c[2]) + ")";
}

// LaplaceSystem's level-0 boundary rules, kept sparse: cut validation, the tiny-theta promotion,
// the Dirichlet table and the effective (smallest-theta) cut per (sample, direction).
struct LevelZeroBoundary {
  const SystemInputView* in = nullptr;
  std::vector<std::int64_t> promoted;                             // sorted
  std::vector<DirichletSample> dirichlet;                         // sorted by sample
  std::vector<std::pair<std::int64_t, std::int32_t>> effective;  // (6 sample + d, cut), sorted
  std::int64_t ignored = 0;

  SampleClass classOf(std::int64_t s) const {
    if (std::binary_search(promoted.begin(), promoted.end(), s)) return SampleClass::Dirichlet;
    return in->classes.of(s);
  }
  std::int32_t dirichletRow(std::int64_t s) const {
    auto it = std::lower_bound(dirichlet.begin(), dirichlet.end(), s,
                               [](const DirichletSample& d, std::int64_t v) { return d.sample < v; });
    return it->valueRow;  // exists: validated
  }
};

LevelZeroBoundary prepareBoundary(const SystemInputView& in) {
  const std::int64_t sampleCount = std::int64_t(in.dims[0]) * in.dims[1] * in.dims[2];
  const auto name = [&](std::int64_t s) { return sampleName(s, in.dims[0], in.dims[1]); };
  const std::vector<Cut>& cuts = *in.cuts;
  LevelZeroBoundary b;
  b.in = &in;
  std::vector<std::int32_t> order;
  for (std::size_t c = 0; c < cuts.size(); ++c) {
    const Cut& cut = cuts[c];
    if (cut.sample < 0 || cut.sample >= sampleCount)
      throw std::invalid_argument("buildCompositeSystem: cut " + std::to_string(c) + " names sample " +
                                  std::to_string(cut.sample) + " outside the grid");
    if (cut.direction < 0 || cut.direction >= kDirections)
      throw std::invalid_argument("buildCompositeSystem: cut at sample " + name(cut.sample) + " has direction " +
                                  std::to_string(cut.direction));
    if (!(cut.theta >= 0.0 && cut.theta <= 1.0))
      throw std::invalid_argument("buildCompositeSystem: cut at sample " + name(cut.sample) + " has theta " +
                                  std::to_string(cut.theta) + " outside [0, 1]");
    if (cut.valueRow < 0)
      throw std::invalid_argument("buildCompositeSystem: cut at sample " + name(cut.sample) + " has a negative value row");
    if (in.classes.of(cut.sample) == SampleClass::Unknown) order.push_back(std::int32_t(c));
    else ++b.ignored;
  }
  std::sort(order.begin(), order.end(), [&](std::int32_t x, std::int32_t y) {
    const Cut& a = cuts[std::size_t(x)];
    const Cut& c = cuts[std::size_t(y)];
    if (a.sample != c.sample) return a.sample < c.sample;
    if (a.direction != c.direction) return a.direction < c.direction;
    if (a.theta != c.theta) return a.theta < c.theta;
    return x < y;
  });
  if (in.dirichlet) b.dirichlet = *in.dirichlet;
  for (std::size_t k = 0; k < order.size();) {  // tiny theta: the smallest cut of a sample decides
    const std::int64_t s = cuts[std::size_t(order[k])].sample;
    std::size_t end = k;
    std::int32_t best = order[k];
    while (end < order.size() && cuts[std::size_t(order[end])].sample == s) {
      if (cuts[std::size_t(order[end])].theta < cuts[std::size_t(best)].theta) best = order[end];
      ++end;
    }
    if (cuts[std::size_t(best)].theta < in.tinyTheta) {
      b.promoted.push_back(s);
      b.dirichlet.push_back({s, cuts[std::size_t(best)].valueRow});
    }
    k = end;
  }
  std::sort(b.dirichlet.begin(), b.dirichlet.end(),
            [](const DirichletSample& x, const DirichletSample& y) { return x.sample < y.sample; });
  const std::int64_t dirichletClasses = in.classes.count(SampleClass::Dirichlet) + std::int64_t(b.promoted.size());
  for (std::size_t k = 0; k < b.dirichlet.size(); ++k) {
    const DirichletSample& d = b.dirichlet[k];
    if (d.sample < 0 || d.sample >= sampleCount)
      throw std::invalid_argument("buildCompositeSystem: Dirichlet value for sample " + std::to_string(d.sample) +
                                  " outside the grid");
    if (b.classOf(d.sample) != SampleClass::Dirichlet)
      throw std::invalid_argument("buildCompositeSystem: Dirichlet value for sample " + name(d.sample) +
                                  ", which is not a Dirichlet sample");
    if (k > 0 && b.dirichlet[k - 1].sample == d.sample)
      throw std::invalid_argument("buildCompositeSystem: two Dirichlet values for sample " + name(d.sample));
    if (d.valueRow < 0)
      throw std::invalid_argument("buildCompositeSystem: Dirichlet sample " + name(d.sample) + " has a negative value row");
  }
  if (std::int64_t(b.dirichlet.size()) != dirichletClasses)
    throw std::invalid_argument("buildCompositeSystem: " + std::to_string(dirichletClasses) + " Dirichlet samples but " +
                                std::to_string(b.dirichlet.size()) + " Dirichlet values");
  for (std::int32_t c : order) {  // sorted by theta within (sample, direction): the first wins
    const Cut& cut = cuts[std::size_t(c)];
    if (std::binary_search(b.promoted.begin(), b.promoted.end(), cut.sample)) {
      ++b.ignored;
      continue;
    }
    const std::int64_t key = 6 * cut.sample + cut.direction;
    if (!b.effective.empty() && b.effective.back().first == key) ++b.ignored;
    else b.effective.push_back({key, c});
  }
  return b;
}

// Node kinds, Dirichlet rows and unknown numbering.
void classifyNodes(CompositeSystem& sys, const LevelZeroBoundary& bnd) {
  const std::int32_t n = sys.nodes.size();
  sys.kind.assign(std::size_t(n), NodeKind::Outside);
  sys.valueRow.assign(std::size_t(n), -1);
  const auto& d = sys.dims;
  tbb::parallel_for(std::int32_t(0), n, [&](std::int32_t v) {
    const std::uint64_t key = sys.nodes.nodes.keys[std::size_t(v)];
    const std::int64_t x = keyX(key), y = keyY(key), z = keyZ(key);
    SampleClass cls = SampleClass::Outside;
    std::int64_t s = -1;
    if (x < d[0] && y < d[1] && z < d[2]) {
      s = x + std::int64_t(d[0]) * (y + std::int64_t(d[1]) * z);
      cls = bnd.classOf(s);
    }
    if (sys.nodes.hangingOf[std::size_t(v)] >= 0) {
      if (cls != SampleClass::Unknown)
        throw std::invalid_argument("buildCompositeSystem: hanging node at sample " + sampleName(s, d[0], d[1]) +
                                    " is not Unknown (layout band too narrow for this input)");
      sys.kind[std::size_t(v)] = NodeKind::Hanging;
    } else if (cls == SampleClass::Unknown) {
      sys.kind[std::size_t(v)] = NodeKind::Free;
    } else if (cls == SampleClass::Dirichlet) {
      sys.kind[std::size_t(v)] = NodeKind::Dirichlet;
      sys.valueRow[std::size_t(v)] = bnd.dirichletRow(s);
    }
  });
  sys.unknownOfNode.assign(std::size_t(n), -1);
  for (std::int32_t v = 0; v < n; ++v)
    if (sys.kind[std::size_t(v)] == NodeKind::Free) {
      sys.unknownOfNode[std::size_t(v)] = std::int32_t(sys.nodeOfUnknown.size());
      sys.nodeOfUnknown.push_back(v);
    }
  sys.unknownCount = std::int32_t(sys.nodeOfUnknown.size());
}

// Every effective cut must sit on a Free level-0 node (else the layout lost it).
void checkCutsCovered(const CompositeSystem& sys, const LevelZeroBoundary& bnd) {
  const auto& d = sys.dims;
  for (const auto& e : bnd.effective) {
    const std::int64_t s = e.first / 6;
    const auto c = SampleIndex(d).ijk(s);
    const std::int32_t v = sys.nodes.find(c[0], c[1], c[2]);
    if (v < 0 || sys.kind[std::size_t(v)] != NodeKind::Free || !(sys.nodes.cornerLevels[std::size_t(v)] & 1u))
      throw std::invalid_argument("buildCompositeSystem: the cut at sample " + sampleName(s, d[0], d[1]) +
                                  " is not on a level-0 node of the layout");
  }
}

// Per node, which directions carry an effective cut and where its cuts start in
// LevelZeroBoundary::effective (both sorted by sample), so rows need no search for them.
struct NodeCuts {
  std::vector<std::uint8_t> mask;
  std::vector<std::int32_t> first;

  NodeCuts(const CompositeSystem& sys, const LevelZeroBoundary& bnd) : mask(std::size_t(sys.nodes.size()), 0),
                                                                      first(std::size_t(sys.nodes.size()), -1) {
    const auto& d = sys.dims;
    std::int32_t v = 0;
    for (std::size_t e = 0; e < bnd.effective.size(); ++e) {
      const std::int64_t sample = bnd.effective[e].first / 6;
      const auto c = SampleIndex(d).ijk(sample);
      const std::uint64_t key = packKey(c[0], c[1], c[2]);
      while (v < sys.nodes.size() && sys.nodes.nodes.keys[std::size_t(v)] < key) ++v;
      if (v == sys.nodes.size() || sys.nodes.nodes.keys[std::size_t(v)] != key) continue;  // checkCutsCovered refuses it
      mask[std::size_t(v)] |= std::uint8_t(1u << (bnd.effective[e].first % 6));
      if (first[std::size_t(v)] < 0) first[std::size_t(v)] = std::int32_t(e);
    }
  }
  const Cut* at(const LevelZeroBoundary& bnd, std::int32_t v, int d) const {
    if (!((mask[std::size_t(v)] >> d) & 1u)) return nullptr;
    for (std::size_t e = std::size_t(first[std::size_t(v)]);; ++e)
      if (bnd.effective[e].first % 6 == d) return &(*bnd.in->cuts)[std::size_t(bnd.effective[e].second)];
  }
};

struct EdgeId {
  std::uint64_t low;   // fine key of the lower end
  std::uint32_t kind;  // 3 level + axis
  bool operator<(const EdgeId& o) const { return low != o.low ? low < o.low : kind < o.kind; }
  bool operator==(const EdgeId& o) const { return low == o.low && kind == o.kind; }
};

struct Entry {
  std::int32_t col;
  std::uint32_t group;  // 0: half-edge terms in generation order, 1: constrained edges by edge id
  EdgeId order;
  double value;
};

// Row assembly with per-block scratch (no per-row allocation).
class RowAssembler {
 public:
  RowAssembler(const CompositeSystem& sys, const AdaptiveLayout& layout, const LevelZeroBoundary& bnd,
               const NodeCuts& cuts, const std::vector<std::int64_t>& depStart, const std::vector<std::int32_t>& dep)
      : sys_(sys), leaves_(layout.leaves), bnd_(bnd), cuts_(cuts), depStart_(depStart), dep_(dep) {}

  // Appends row i's sorted columns/values and terms; returns the cut count of the row.
  std::int64_t row(std::int32_t i, std::vector<std::int32_t>& cols, std::vector<double>& vals,
                   std::vector<std::int32_t>& termRows, std::vector<double>& termWeights) {
    if (stencilRow(i, cols, vals)) return 0;
    entries_.clear();
    constrained_.clear();
    const std::int32_t n = sys_.nodeOfUnknown[std::size_t(i)];
    std::int64_t cuts = 0;
    double diag = 0.0;
    std::uint64_t seq = 0;
    forEachEdge(n, [&](int l, int d, double w, std::int32_t m, std::uint64_t low) {
      if (sys_.kind[std::size_t(m)] == NodeKind::Hanging) {
        constrained_.push_back({low, std::uint32_t(3 * l + (d >> 1))});
        return;
      }
      if (l == 0) {
        cuts += halfEdgeLevelZero(n, d, w, m, diag, seq, termRows, termWeights);
        return;
      }
      if (sys_.kind[std::size_t(m)] != NodeKind::Free)
        throw std::invalid_argument("buildCompositeSystem: a level-" + std::to_string(l) +
                                    " edge reaches a non-Unknown sample (layout band too narrow)");
      diag += w;
      entries_.push_back({sys_.unknownOfNode[std::size_t(m)], 0, {seq++, 0}, -w});
    });
    for (std::int64_t e = depStart_[std::size_t(i)]; e < depStart_[std::size_t(i) + 1]; ++e) {
      const std::int32_t h = sys_.nodes.hangingNode[std::size_t(dep_[std::size_t(e)])];
      forEachEdge(h, [&](int l, int d, double, std::int32_t, std::uint64_t low) {
        constrained_.push_back({low, std::uint32_t(3 * l + (d >> 1))});
      });
    }
    entries_.push_back({i, 0, {seq++, 0}, diag});
    std::sort(constrained_.begin(), constrained_.end());
    constrained_.erase(std::unique(constrained_.begin(), constrained_.end()), constrained_.end());
    for (const EdgeId& e : constrained_) addConstrainedEdge(i, e);
    // A total order (group-0 entries carry their generation number, group-1 ones their edge), so
    // std::sort's result is unique; diagonal sums stay in generation order (LaplaceSystem's).
    std::sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) {
      if (a.col != b.col) return a.col < b.col;
      if (a.group != b.group) return a.group < b.group;
      return a.order < b.order;
    });
    for (std::size_t k = 0; k < entries_.size();) {
      double v = entries_[k].value;
      std::size_t e = k + 1;
      for (; e < entries_.size() && entries_[e].col == entries_[k].col; ++e) v += entries_[e].value;
      if (v != 0.0 || entries_[k].col == i) {
        cols.push_back(entries_[k].col);
        vals.push_back(v);
      }
      k = e;
    }
    return cuts;
  }

 private:
  // The fast path (most rows: the interior of each level and level 0's band away from the cage):
  // a node of one level l whose 8 level-l cells are all leaves, no hanging node depending on it,
  // no cut (level 0), and 6 Free neighbours. Its row is the 7-point stencil with weight 2^l per
  // edge (4 leaves x 2^l / 4), which is what the general path sums to: the same entries, and the
  // diagonal a sum of equal dyadic weights, exact in any order. Returns false to leave the row
  // (and any error it holds) to the general path.
  bool stencilRow(std::int32_t i, std::vector<std::int32_t>& cols, std::vector<double>& vals) const {
    if (depStart_[std::size_t(i)] != depStart_[std::size_t(i) + 1]) return false;
    const std::int32_t n = sys_.nodeOfUnknown[std::size_t(i)];
    const std::uint16_t levels = sys_.nodes.cornerLevels[std::size_t(n)];
    if (levels == 0 || (levels & (levels - 1)) != 0) return false;
    const int l = __builtin_ctz(levels);
    if (l == 0 && cuts_.mask[std::size_t(n)]) return false;
    const std::uint64_t key = sys_.nodes.nodes.keys[std::size_t(n)];
    const std::int64_t p[3] = {keyX(key), keyY(key), keyZ(key)};
    if (leafCellMask(leaves_[std::size_t(l)], p[0] >> l, p[1] >> l, p[2] >> l) != 0xFF) return false;
    const std::int64_t s = std::int64_t(1) << l;
    std::pair<std::int32_t, double> e[7];
    for (int d = 0; d < kDirections; ++d) {
      std::int64_t q[3] = {p[0], p[1], p[2]};
      q[d >> 1] += (d & 1) ? s : -s;
      const std::int32_t guess = d == 0 ? n - 1 : n + 1;
      const bool adjacent = l == 0 && d < 2 && guess >= 0 && guess < sys_.nodes.size() &&
                            sys_.nodes.nodes.keys[std::size_t(guess)] == packKey(q[0], q[1], q[2]);
      const std::int32_t m = adjacent ? guess : sys_.nodes.find(q[0], q[1], q[2]);
      if (m < 0 || sys_.kind[std::size_t(m)] != NodeKind::Free) return false;
      if (l == 0 && cuts_.at(bnd_, m, d ^ 1)) return false;  // one-sided cut: the general path says so
      e[d] = {sys_.unknownOfNode[std::size_t(m)], -edgeWeightFromMask(0xFF, l, d)};
    }
    double diag = 0.0;
    for (int d = 0; d < kDirections; ++d) diag -= e[d].second;
    e[6] = {i, diag};
    for (int a = 1; a < 7; ++a)  // insertion sort by column (distinct columns)
      for (int b = a; b > 0 && e[b].first < e[b - 1].first; --b) std::swap(e[b], e[b - 1]);
    for (const auto& [c, v] : e) {
      cols.push_back(c);
      vals.push_back(v);
    }
    return true;
  }

  // f(level, direction, weight, neighbour node, fine key of the edge's lower end) for every leaf
  // edge at node n, levels ascending, directions 0..5.
  template <class F>
  void forEachEdge(std::int32_t n, const F& f) const {
    const std::uint64_t key = sys_.nodes.nodes.keys[std::size_t(n)];
    const std::int64_t p[3] = {keyX(key), keyY(key), keyZ(key)};
    const std::uint16_t mask = sys_.nodes.cornerLevels[std::size_t(n)];
    for (int l = 0; l < int(leaves_.size()); ++l) {
      if (!(mask & (1u << l))) continue;
      const std::int64_t s = std::int64_t(1) << l;
      const std::uint8_t cells = leafCellMask(leaves_[std::size_t(l)], p[0] >> l, p[1] >> l, p[2] >> l);
      for (int d = 0; d < kDirections; ++d) {
        const double w = edgeWeightFromMask(cells, l, d);
        if (w == 0.0) continue;
        std::int64_t q[3] = {p[0], p[1], p[2]};
        q[d >> 1] += (d & 1) ? s : -s;
        // Along x at level 0 the neighbour is usually the next key: try it before searching.
        const std::int32_t guess = d == 0 ? n - 1 : n + 1;
        const bool adjacent = l == 0 && d < 2 && guess >= 0 && guess < sys_.nodes.size() &&
                              sys_.nodes.nodes.keys[std::size_t(guess)] == packKey(q[0], q[1], q[2]);
        const std::int32_t m = adjacent ? guess : sys_.nodes.find(q[0], q[1], q[2]);
        if (m < 0) throw std::logic_error("buildCompositeSystem: a leaf edge ends at no node");
        f(l, d, w, m, (d & 1) ? key : packKey(q[0], q[1], q[2]));
      }
    }
  }

  // LaplaceSystem's rules for the level-0 segment from Free node n in direction d.
  std::int64_t halfEdgeLevelZero(std::int32_t n, int d, double w, std::int32_t m, double& diag, std::uint64_t& seq,
                                 std::vector<std::int32_t>& termRows, std::vector<double>& termWeights) {
    const auto& dims = sys_.dims;
    const std::uint64_t key = sys_.nodes.nodes.keys[std::size_t(n)];
    const std::int64_t s = keyX(key) + std::int64_t(dims[0]) * (keyY(key) + std::int64_t(dims[1]) * keyZ(key));
    const NodeKind mk = sys_.kind[std::size_t(m)];
    const Cut* cut = cuts_.at(bnd_, n, d);
    if ((cut || mk != NodeKind::Free) && w != 1.0)
      throw std::invalid_argument("buildCompositeSystem: the boundary at sample " + sampleName(s, dims[0], dims[1]) +
                                  " is not inside the level-0 band of the layout");
    if (cut) {
      const double v = w * (1.0 / cut->theta);  // theta >= tinyTheta > 0 here
      diag += v;
      termRows.push_back(cut->valueRow);
      termWeights.push_back(v);
      return 1;
    }
    if (mk == NodeKind::Outside)
      throw std::invalid_argument("buildCompositeSystem: Unknown sample " + sampleName(s, dims[0], dims[1]) +
                                  " has an Outside neighbour (or the grid's edge) in direction " + std::to_string(d) +
                                  " and no cut on that segment");
    diag += w;
    if (mk == NodeKind::Dirichlet) {
      termRows.push_back(sys_.valueRow[std::size_t(m)]);
      termWeights.push_back(w);
      return 0;
    }
    const std::uint64_t mkey = sys_.nodes.nodes.keys[std::size_t(m)];
    const std::int64_t t = keyX(mkey) + std::int64_t(dims[0]) * (keyY(mkey) + std::int64_t(dims[1]) * keyZ(mkey));
    if (cuts_.at(bnd_, m, d ^ 1))
      throw std::invalid_argument("buildCompositeSystem: the segment from sample " + sampleName(t, dims[0], dims[1]) +
                                  " to sample " + sampleName(s, dims[0], dims[1]) +
                                  " is cut from one end only (cuts must be given from both Unknown ends)");
    entries_.push_back({sys_.unknownOfNode[std::size_t(m)], 0, {seq++, 0}, -w});
    return 0;
  }

  // Node v as a combination of unknowns, scaled by sign, appended to delta_.
  void appendCombination(std::int32_t v, double sign) {
    const std::int32_t h = sys_.nodes.hangingOf[std::size_t(v)];
    if (h < 0) {
      if (sys_.kind[std::size_t(v)] != NodeKind::Free)
        throw std::invalid_argument("buildCompositeSystem: an edge at a hanging node reaches a non-Unknown sample");
      delta_.push_back({sys_.unknownOfNode[std::size_t(v)], sign});
      return;
    }
    for (std::int64_t e = sys_.nodes.constraintStart[std::size_t(h)]; e < sys_.nodes.constraintStart[std::size_t(h) + 1]; ++e) {
      const std::int32_t r = sys_.nodes.constraintNode[std::size_t(e)];
      if (sys_.kind[std::size_t(r)] != NodeKind::Free)
        throw std::invalid_argument("buildCompositeSystem: a hanging node depends on a non-Unknown sample");
      delta_.push_back({sys_.unknownOfNode[std::size_t(r)], sign * sys_.nodes.constraintWeight[std::size_t(e)]});
    }
  }

  // w (u_a - u_b)^2 of one constrained edge: row i gets w delta_i delta_j for every j.
  void addConstrainedEdge(std::int32_t i, const EdgeId& e) {
    const int l = int(e.kind / 3), axis = int(e.kind % 3);
    const std::int64_t s = std::int64_t(1) << l;
    std::int64_t p[3] = {keyX(e.low), keyY(e.low), keyZ(e.low)};
    const std::int32_t a = sys_.nodes.find(p[0], p[1], p[2]);
    const double w = leafEdgeWeight(leaves_, l, p[0] >> l, p[1] >> l, p[2] >> l, 2 * axis + 1);
    p[axis] += s;
    const std::int32_t b = sys_.nodes.find(p[0], p[1], p[2]);
    delta_.clear();
    appendCombination(a, 1.0);
    appendCombination(b, -1.0);
    std::sort(delta_.begin(), delta_.end());  // dyadic weights: sums exact in any order
    std::size_t out = 0;
    for (std::size_t k = 0; k < delta_.size(); ++k) {
      if (out > 0 && delta_[out - 1].first == delta_[k].first) delta_[out - 1].second += delta_[k].second;
      else delta_[out++] = delta_[k];
    }
    delta_.resize(out);
    double di = 0.0;
    for (const auto& d : delta_)
      if (d.first == i) di = d.second;
    if (di == 0.0) return;
    for (const auto& d : delta_)
      if (d.second != 0.0) entries_.push_back({d.first, 1, e, w * (di * d.second)});
  }

  const CompositeSystem& sys_;
  const std::vector<SparseCells>& leaves_;
  const LevelZeroBoundary& bnd_;
  const NodeCuts& cuts_;
  const std::vector<std::int64_t>& depStart_;
  const std::vector<std::int32_t>& dep_;
  std::vector<Entry> entries_;
  std::vector<EdgeId> constrained_;
  std::vector<std::pair<std::int32_t, double>> delta_;
};

// Unknown -> hanging nodes whose constraint names it (CSR, hanging order within each unknown).
void dependents(const CompositeSystem& sys, std::vector<std::int64_t>& start, std::vector<std::int32_t>& dep) {
  const OctreeNodes& t = sys.nodes;
  start.assign(std::size_t(sys.unknownCount) + 1, 0);
  for (std::int32_t r : t.constraintNode) ++start[std::size_t(sys.unknownOfNode[std::size_t(r)]) + 1];
  for (std::int32_t i = 0; i < sys.unknownCount; ++i) start[std::size_t(i) + 1] += start[std::size_t(i)];
  dep.assign(t.constraintNode.size(), 0);
  std::vector<std::int64_t> fill(start.begin(), start.end() - 1);
  for (std::size_t h = 0; h < t.hangingNode.size(); ++h)
    for (std::int64_t e = t.constraintStart[h]; e < t.constraintStart[h + 1]; ++e)
      dep[std::size_t(fill[std::size_t(sys.unknownOfNode[std::size_t(t.constraintNode[std::size_t(e)])])]++)] = std::int32_t(h);
}

void assembleRows(CompositeSystem& sys, const AdaptiveLayout& layout, const LevelZeroBoundary& bnd) {
  for (std::int32_t r : sys.nodes.constraintNode)
    if (sys.kind[std::size_t(r)] != NodeKind::Free)
      throw std::invalid_argument("buildCompositeSystem: a hanging node depends on a non-Unknown sample");
  std::vector<std::int64_t> depStart;
  std::vector<std::int32_t> dep;
  dependents(sys, depStart, dep);
  const std::int32_t n = sys.unknownCount;
  const std::int32_t blocks = (n + kRowBlock - 1) / kRowBlock;
  struct Block {
    std::vector<std::int64_t> rowEnd, termEnd;
    std::vector<std::int32_t> cols, termRows;
    std::vector<double> vals, termWeights;
    std::int64_t cuts = 0;
  };
  std::vector<Block> out(static_cast<std::size_t>(blocks));
  const NodeCuts cuts(sys, bnd);
  tbb::parallel_for(std::int32_t(0), blocks, [&](std::int32_t b) {
    RowAssembler rows(sys, layout, bnd, cuts, depStart, dep);
    Block& o = out[std::size_t(b)];
    o.cols.reserve(std::size_t(kRowBlock) * 8);  // most rows are 7-point stencils: no regrowth
    o.vals.reserve(std::size_t(kRowBlock) * 8);
    o.rowEnd.reserve(std::size_t(kRowBlock));
    o.termEnd.reserve(std::size_t(kRowBlock));
    for (std::int32_t i = b * kRowBlock; i < std::min(n, (b + 1) * kRowBlock); ++i) {
      o.cuts += rows.row(i, o.cols, o.vals, o.termRows, o.termWeights);
      o.rowEnd.push_back(std::int64_t(o.cols.size()));
      o.termEnd.push_back(std::int64_t(o.termRows.size()));
    }
  });
  CsrMatrix& a = sys.matrix;
  a.rows = a.cols = n;
  a.rowStart.assign(1, 0);
  sys.termStart.assign(1, 0);
  std::size_t nnz = 0, terms = 0;
  for (const Block& o : out) {
    nnz += o.cols.size();
    terms += o.termRows.size();
  }
  a.rowStart.reserve(std::size_t(n) + 1);
  a.column.reserve(nnz);
  a.value.reserve(nnz);
  sys.termStart.reserve(std::size_t(n) + 1);
  sys.termRow.reserve(terms);
  sys.termWeight.reserve(terms);
  for (const Block& o : out) {
    const std::int64_t base = std::int64_t(a.column.size()), termBase = std::int64_t(sys.termRow.size());
    a.column.insert(a.column.end(), o.cols.begin(), o.cols.end());
    a.value.insert(a.value.end(), o.vals.begin(), o.vals.end());
    for (std::int64_t e : o.rowEnd) a.rowStart.push_back(base + e);
    sys.termRow.insert(sys.termRow.end(), o.termRows.begin(), o.termRows.end());
    sys.termWeight.insert(sys.termWeight.end(), o.termWeights.begin(), o.termWeights.end());
    for (std::int64_t e : o.termEnd) sys.termStart.push_back(termBase + e);
    sys.cutCount += o.cuts;
  }
}

void listStoredNodes(CompositeSystem& sys) {
  std::size_t total = 0;
  for (const auto& c : sys.nodes.corners) total += c.keys.size();
  sys.stored.reserve(total);
  for (std::size_t l = 0; l < sys.nodes.corners.size(); ++l) {
    const auto& keys = sys.nodes.corners[l].keys;
    for (std::size_t c = 0; c < keys.size(); ++c)
      sys.stored.push_back({std::int32_t(l), keyX(keys[c]), keyY(keys[c]), keyZ(keys[c]), sys.nodes.cornerNode[l][c]});
  }
}

}  // namespace

CompositeSystem buildCompositeSystem(const LaplaceSystemInput& input, const AdaptiveLayout& layout) {
  if (layout.dims != std::array<std::int32_t, 3>{input.nx, input.ny, input.nz})
    throw std::invalid_argument("buildCompositeSystem: the layout was built for another grid");
  if (std::int64_t(input.classes.size()) != std::int64_t(input.nx) * input.ny * input.nz)
    throw std::invalid_argument("buildCompositeSystem: classes has the wrong size");
  return buildCompositeSystem(SystemInputView::of(input), layout);
}

CompositeSystem buildCompositeSystem(const SystemInputView& input, const AdaptiveLayout& layout) {
  if (layout.dims != input.dims) throw std::invalid_argument("buildCompositeSystem: the layout was built for another grid");
  const LevelZeroBoundary bnd = prepareBoundary(input);
  CompositeSystem sys;
  sys.dims = layout.dims;
  sys.nodes = buildOctreeNodes(layout.leaves);
  classifyNodes(sys, bnd);
  checkCutsCovered(sys, bnd);
  assembleRows(sys, layout, bnd);
  sys.dirichlet = bnd.dirichlet;
  sys.promotedSamples = bnd.promoted;
  sys.ignoredCuts = bnd.ignored;
  listStoredNodes(sys);
  return sys;
}

std::int64_t CompositeSystem::edgeHangingNodes() const {
  return std::count(nodes.hangingKind.begin(), nodes.hangingKind.end(), std::uint8_t(1));
}
std::int64_t CompositeSystem::faceHangingNodes() const {
  return std::count(nodes.hangingKind.begin(), nodes.hangingKind.end(), std::uint8_t(2));
}

std::array<std::int32_t, 3> CompositeSystem::position(std::int32_t n) const {
  const std::uint64_t k = nodes.nodes.keys[std::size_t(n)];
  return {keyX(k), keyY(k), keyZ(k)};
}

void CompositeSystem::assembleRhs(const BoundaryValues& values, std::int32_t firstColumn, int lanes, double* b) const {
  const std::int32_t rows = values.rows();
  for (std::int32_t r : termRow)
    if (r >= rows)
      throw std::invalid_argument("CompositeSystem::assembleRhs: value row " + std::to_string(r) +
                                  " but the table has " + std::to_string(rows) + " rows");
  const std::int32_t lastColumn = firstColumn + lanes;
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, unknownCount, 1024), [&](const tbb::blocked_range<std::int32_t>& rg) {
    for (std::int32_t i = rg.begin(); i < rg.end(); ++i) {
      double* bi = b + std::size_t(i) * lanes;
      std::fill(bi, bi + lanes, 0.0);
      for (std::int64_t t = termStart[std::size_t(i)]; t < termStart[std::size_t(i) + 1]; ++t) {
        const std::int32_t row = termRow[std::size_t(t)];
        const double w = termWeight[std::size_t(t)];
        for (std::int64_t e = values.rowStart[std::size_t(row)]; e < values.rowStart[std::size_t(row) + 1]; ++e) {
          const std::int32_t c = values.column[std::size_t(e)];
          if (c >= firstColumn && c < lastColumn) bi[c - firstColumn] += w * values.value[std::size_t(e)];
        }
      }
    }
  });
}

void CompositeSystem::expand(const double* x, int lanes, const BoundaryValues& values, std::int32_t firstColumn,
                             double* nodeValues) const {
  const std::int32_t lastColumn = firstColumn + lanes;
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, nodes.size(), 1024), [&](const tbb::blocked_range<std::int32_t>& rg) {
    for (std::int32_t v = rg.begin(); v < rg.end(); ++v) {
      double* out = nodeValues + std::size_t(v) * lanes;
      switch (kind[std::size_t(v)]) {
        case NodeKind::Free: {
          const double* xi = x + std::size_t(unknownOfNode[std::size_t(v)]) * lanes;
          std::copy(xi, xi + lanes, out);
          break;
        }
        case NodeKind::Hanging: {
          std::fill(out, out + lanes, 0.0);
          const std::int32_t h = nodes.hangingOf[std::size_t(v)];
          for (std::int64_t e = nodes.constraintStart[std::size_t(h)]; e < nodes.constraintStart[std::size_t(h) + 1]; ++e) {
            const double w = nodes.constraintWeight[std::size_t(e)];
            const double* xr = x + std::size_t(unknownOfNode[std::size_t(nodes.constraintNode[std::size_t(e)])]) * lanes;
            for (int l = 0; l < lanes; ++l) out[l] += w * xr[l];
          }
          break;
        }
        case NodeKind::Dirichlet: {
          std::fill(out, out + lanes, 0.0);
          const std::int32_t row = valueRow[std::size_t(v)];
          if (row >= values.rows())
            throw std::invalid_argument("CompositeSystem::expand: value row " + std::to_string(row) +
                                        " but the table has " + std::to_string(values.rows()) + " rows");
          for (std::int64_t e = values.rowStart[std::size_t(row)]; e < values.rowStart[std::size_t(row) + 1]; ++e) {
            const std::int32_t c = values.column[std::size_t(e)];
            if (c >= firstColumn && c < lastColumn) out[c - firstColumn] += values.value[std::size_t(e)];
          }
          break;
        }
        case NodeKind::Outside:
          std::fill(out, out + lanes, std::numeric_limits<double>::quiet_NaN());
          break;
      }
    }
  });
}

}  // namespace cagebake::harmonic
