// The band planner's passes (band_planner.h, exterior_band.h).
#include "band_planner.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace cagebake::harmonic {
namespace {

// out[s] = 1 where some in[] sample within `width` along `axis` is set.
void dilateAxis(const std::vector<std::uint8_t>& in, std::vector<std::uint8_t>& out, const std::int64_t dims[3], int axis,
                int width) {
  const std::int64_t strides[3] = {1, dims[0], dims[0] * dims[1]};
  const std::int64_t n = dims[axis], stride = strides[axis];
  const std::int64_t total = dims[0] * dims[1] * dims[2];
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, total, 1 << 14), [&](const tbb::blocked_range<std::int64_t>& r) {
    for (std::int64_t s = r.begin(); s != r.end(); ++s) {
      const std::int64_t i = (s / stride) % n;
      std::uint8_t v = 0;
      for (std::int64_t o = std::max<std::int64_t>(-width, -i); o <= width && i + o < n && !v; ++o) v = in[std::size_t(s + o * stride)];
      out[std::size_t(s)] = v;
    }
  });
}

// Calls f(dx, dy, dz) for the 26 neighbour directions, z slowest (the order recipes list them).
template <class F>
void forEachDirection(F&& f) {
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dx || dy || dz) f(dx, dy, dz);
}

constexpr int kAxisStep[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};

}  // namespace

BandPlanner::BandPlanner(const LaplaceSystem& system, const std::vector<Cut>& cuts, const std::vector<WallCut>* walls)
    : dirichlet_(system.dirichlet),
      unknownOfSample_(&system.unknownOfSample),
      cuts_(cuts),
      walls_(walls),
      dims_{system.nx, system.ny, system.nz},
      total_(dims_[0] * dims_[1] * dims_[2]) {
  classes_.dims = {system.nx, system.ny, system.nz};
  classes_.dense = system.classes.data();
}

BandPlanner::BandPlanner(const BlockClasses& classes, const std::vector<DirichletSample>& dirichlet,
                         const std::vector<Cut>& cuts, const std::vector<WallCut>* walls)
    : dirichlet_(dirichlet),
      cuts_(cuts),
      walls_(walls),
      dims_{classes.dims[0], classes.dims[1], classes.dims[2]},
      total_(dims_[0] * dims_[1] * dims_[2]),
      blocks_(&classes) {
  classes_.dims = classes.dims;
  classes_.blocks = &classes;
}

ValuedSamples BandPlanner::planSparse(int width, const std::vector<std::int64_t>& alsoValued) {
  if (!blocks_) throw std::logic_error("BandPlanner::planSparse needs block classes");
  indexSamplesSparse(width, alsoValued);
  return planPasses();
}

ValuedSamples BandPlanner::plan(int width, const std::vector<std::uint8_t>* alsoValued) {
  if (blocks_) throw std::logic_error("BandPlanner::plan needs dense classes");
  indexSamples(bandMask(width, alsoValued));
  return planPasses();
}

ValuedSamples BandPlanner::planPasses() {
  classifyInterior();
  ghostPass();
  wallPass(true);  // opposite-sided walls first: the line passes then extrapolate from their exact values
  linePasses();
  wallPass(false);  // the other walls (clipped corners among them) only where the line passes reach nothing
  reachPass();
  thinGhostPass();
  planePasses();
  meanPasses();
  v_.unresolvedBand = remaining_;
  v_.bandSamples = std::int64_t(v_.recipes.size());
  dropUnresolved();
  linkRecipes();
  return std::move(v_);
}

// The interior dilated by `width` along each axis in turn (a Chebyshev ball), or'ed with
// alsoValued.
std::vector<std::uint8_t> BandPlanner::bandMask(int width, const std::vector<std::uint8_t>* alsoValued) const {
  std::vector<std::uint8_t> near(static_cast<std::size_t>(total_)), tmp(static_cast<std::size_t>(total_));
  for (std::int64_t s = 0; s < total_; ++s) near[std::size_t(s)] = interior(s) ? 1 : 0;
  dilateAxis(near, tmp, dims_, 0, width);
  dilateAxis(tmp, near, dims_, 1, width);
  dilateAxis(near, tmp, dims_, 2, width);
  tmp.swap(near);
  std::vector<std::uint8_t>().swap(tmp);
  if (alsoValued) {
    if (alsoValued->size() != near.size()) throw std::invalid_argument("planValuedSamples: alsoValued has the wrong size");
    for (std::size_t s = 0; s < near.size(); ++s) near[s] |= (*alsoValued)[s];
  }
  return near;
}

// The valued samples in flat order, and valuedOf_.
void BandPlanner::indexSamples(const std::vector<std::uint8_t>& mask) {
  valuedOf_.assign(std::size_t(total_), -1);
  for (std::int64_t s = 0; s < total_; ++s) {
    if (!mask[std::size_t(s)]) continue;
    valuedOf_[std::size_t(s)] = std::int32_t(v_.samples.size());
    v_.samples.push_back(s);
  }
}

// Unknown and Dirichlet samples take their values from the solve (pass 0); the rest are band.
void BandPlanner::classifyInterior() {
  const std::size_t count = v_.samples.size();
  v_.kind.resize(count);
  v_.source.assign(count, -1);
  pass_.assign(count, kUnset);
  for (std::size_t i = 0; i < count; ++i) {
    const std::int64_t s = v_.samples[i];
    if (classes_.of(s) == SampleClass::Unknown) {
      v_.kind[i] = ValuedKind::Unknown;
      v_.source[i] = unknownOfSample_ ? (*unknownOfSample_)[std::size_t(s)] : -1;
      pass_[i] = 0;
    } else {
      v_.kind[i] = ValuedKind::Band;
    }
  }
  for (const DirichletSample& d : dirichlet_) {
    const std::int32_t i = valuedOf(d.sample);
    if (i < 0) continue;  // sparse: never (a Dirichlet sample has a tiny cut, so an exterior neighbour)
    v_.kind[std::size_t(i)] = ValuedKind::Dirichlet;
    v_.source[std::size_t(i)] = d.valueRow;
    pass_[std::size_t(i)] = 0;
  }
}

std::int32_t BandPlanner::termCount(RecipeKind kind) const {
  return std::int32_t(kind == RecipeKind::Plane ? v_.planeTerms.size() : v_.lineTerms.size());
}

void BandPlanner::addGhost(std::size_t p, std::size_t q, std::uint8_t value) {
  Recipe r{pending_[p].band, std::int32_t(v_.ghostTerms.size()), 0, RecipeKind::Ghost};
  for (std::size_t k = p; k < q; ++k) v_.ghostTerms.push_back(pending_[k].term);
  r.termEnd = std::int32_t(v_.ghostTerms.size());
  v_.recipes.push_back(r);
  pass_[std::size_t(pending_[p].band)] = value;
}

template <class TermsFor>
std::int64_t BandPlanner::valuePass(RecipeKind kind, std::uint8_t value, TermsFor&& termsFor) {
  std::int64_t valued = 0;
  for (std::size_t i = 0; i < v_.samples.size(); ++i) {
    if (pass_[i] != kUnset) continue;
    const std::int64_t s = v_.samples[i];
    std::int64_t c[3];
    coordinatesOf(s, c);
    Recipe r{std::int32_t(i), termCount(kind), 0, kind};
    termsFor(s, c, r.termBegin);
    r.termEnd = termCount(kind);
    if (r.termEnd > r.termBegin) {
      v_.recipes.push_back(r);
      pass_[i] = value;
      --remaining_;
      ++valued;
    }
  }
  return valued;
}

// Pass 1: ghost values from the cuts whose far end is an exterior sample; groups with too little
// weight wait for the thin-ghost pass.
void BandPlanner::ghostPass() {
  const std::int64_t strides[6] = {-1, 1, -dims_[0], dims_[0], -dims_[0] * dims_[1], dims_[0] * dims_[1]};
  for (const Cut& c : cuts_) {
    if (!interior(c.sample)) continue;
    const std::int64_t e = c.sample + strides[c.direction];  // in the grid: the margin keeps cuts away from its edge
    if (interior(e)) continue;
    const std::int32_t band = valuedOf(e);
    if (band < 0) continue;
    pending_.push_back({band, {valuedOf(c.sample), c.theta, c.valueRow}});
  }
  std::stable_sort(pending_.begin(), pending_.end(), [](const Pending& a, const Pending& b) { return a.band < b.band; });
  for (std::size_t p = 0; p < pending_.size();) {
    std::size_t q = p;
    double weight = 0.0;
    for (; q < pending_.size() && pending_[q].band == pending_[p].band; ++q) weight += pending_[q].term.theta;
    if (weight >= ValuedSamples::kMinGhostWeight) addGhost(p, q, 1);
    else if (weight >= ValuedSamples::kMinThinGhostWeight) lightGhosts_.push_back({p, q});
    p = q;
  }
  v_.passes = 1;
  remaining_ = 0;
  for (std::uint8_t p : pass_) remaining_ += p == kUnset;
}

// Wall pass: exact boundary values of two crossings on one axis segment, extended to E.
void BandPlanner::wallPass(bool oppositeOnly) {
  if (remaining_ == 0 || !walls_ || walls_->empty()) return;
  std::vector<std::pair<std::int32_t, ValuedSamples::WallTerm>> found;
  for (const WallCut& w : *walls_) {
    if (oppositeOnly && !w.opposite) continue;
    const std::int32_t i = valuedOf(w.sample);
    if (i < 0 || pass_[std::size_t(i)] != kUnset || !(w.theta2 > w.theta1)) continue;
    const double a = w.theta1 / (w.theta2 - w.theta1);
    if (a <= ValuedSamples::kMaxWallAmplification) found.push_back({i, {w.row1, w.row2, a}});
  }
  std::stable_sort(found.begin(), found.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  const std::uint8_t current = std::uint8_t(v_.passes + 1);
  for (std::size_t p = 0; p < found.size();) {
    Recipe r{found[p].first, std::int32_t(v_.wallTerms.size()), 0, RecipeKind::Wall};
    std::size_t q = p;
    for (; q < found.size() && found[q].first == found[p].first; ++q) v_.wallTerms.push_back(found[q].second);
    r.termEnd = std::int32_t(v_.wallTerms.size());
    v_.recipes.push_back(r);
    pass_[std::size_t(r.target)] = current;
    --remaining_;
    ++v_.wallBand;
    p = q;
  }
  if (!found.empty()) v_.passes = current;
}

// Line passes: linear extrapolation along the 26 directions from samples valued earlier.
void BandPlanner::linePasses() {
  const std::uint8_t firstLine = std::uint8_t(v_.passes + 1);
  for (std::uint8_t current = firstLine; current < firstLine + ValuedSamples::kMaxLinePasses && remaining_ > 0; ++current) {
    const std::int64_t valued = valuePass(RecipeKind::Line, current, [&](std::int64_t s, const std::int64_t* c, std::int32_t) {
      forEachDirection([&](int dx, int dy, int dz) {
        if (!inGrid(c, 2, dx, dy, dz)) return;
        const std::int64_t step = stepOf(dx, dy, dz);
        const std::int32_t a = valuedOf(s + step), b = valuedOf(s + 2 * step);
        if (!valuedBefore(a, current) || !valuedBefore(b, current)) return;
        v_.lineTerms.push_back({a, b});
      });
    });
    if (valued == 0) break;
    v_.passes = current;
  }
}

// Reach pass: linear extrapolation from the first two consecutive samples valued above, along
// each direction, however far (up to kMaxReach); only the nearest directions count.
void BandPlanner::reachPass() {
  if (remaining_ == 0) return;
  const std::uint8_t reach = std::uint8_t(v_.passes + 1);
  valuePass(RecipeKind::Line, reach, [&](std::int64_t s, const std::int64_t* c, std::int32_t termBegin) {
    int best = ValuedSamples::kMaxReach + 1;
    forEachDirection([&](int dx, int dy, int dz) {
      const std::int64_t step = stepOf(dx, dy, dz);
      for (int m = 1; m <= std::min(best, ValuedSamples::kMaxReach) && inGrid(c, m + 1, dx, dy, dz); ++m) {
        const std::int32_t a = valuedOf(s + m * step);
        if (!valuedBefore(a, reach)) continue;  // walk on to the first early sample
        const std::int32_t b = valuedOf(s + (m + 1) * step);
        if (valuedBefore(b, reach)) {
          if (m < best) {  // a nearer direction: drop the farther ones found so far
            best = m;
            v_.lineTerms.resize(std::size_t(termBegin));
          }
          v_.lineTerms.push_back({a, b, m});
        }
        return;
      }
    });
  });
  v_.passes = reach;
}

// Thin-ghost pass: the ghost values left out of pass 1 for their small thetas, for the samples
// nothing above reached (beside a feature thinner than half a voxel, whose inside samples are
// all within ~0.25 voxel of its faces). A cut at theta from A amplifies A's error by 1/theta
// at E, but a point inside the cage between A and the cut gives E a trilinear weight <= theta.
void BandPlanner::thinGhostPass() {
  if (remaining_ == 0 || lightGhosts_.empty()) return;
  const std::uint8_t current = std::uint8_t(v_.passes + 1);
  std::int64_t valued = 0;
  for (const auto& [p, q] : lightGhosts_) {
    if (pass_[std::size_t(pending_[p].band)] != kUnset) continue;
    addGhost(p, q, current);
    --remaining_;
    ++valued;
  }
  v_.thinGhostBand = valued;
  if (valued > 0) v_.passes = current;
}

// Plane passes: parallelogram completions over perpendicular axis pairs.
void BandPlanner::planePasses() {
  for (int round = 0; round < ValuedSamples::kMaxPlanePasses && remaining_ > 0; ++round) {
    const std::uint8_t current = std::uint8_t(v_.passes + 1);
    const std::int64_t valued = valuePass(RecipeKind::Plane, current, [&](std::int64_t s, const std::int64_t* c, std::int32_t) {
      const auto earlier = [&](int dx, int dy, int dz) -> std::int32_t {
        if (!inGrid(c, 1, dx, dy, dz)) return -1;
        const std::int32_t k = valuedOf(s + stepOf(dx, dy, dz));
        return valuedBefore(k, current) ? k : -1;
      };
      for (int d1 = 0; d1 < 6; ++d1)
        for (int d2 = d1 + 1; d2 < 6; ++d2) {
          if (d1 / 2 == d2 / 2) continue;  // the same axis
          const int* p = kAxisStep[d1];
          const int* q = kAxisStep[d2];
          const std::int32_t a = earlier(p[0], p[1], p[2]), b = earlier(q[0], q[1], q[2]);
          const std::int32_t ab = earlier(p[0] + q[0], p[1] + q[1], p[2] + q[2]);
          if (a >= 0 && b >= 0 && ab >= 0) v_.planeTerms.push_back({a, b, ab});
        }
    });
    v_.planeBand += valued;
    if (valued == 0) break;
    v_.passes = current;
  }
}

// Last passes: the mean of the valued 26 neighbours.
void BandPlanner::meanPasses() {
  const std::uint8_t firstMean = std::uint8_t(v_.passes + 1);
  for (std::uint8_t current = firstMean; current < firstMean + 2 && remaining_ > 0; ++current) {
    v_.averagedBand += valuePass(RecipeKind::Mean, current, [&](std::int64_t s, const std::int64_t* c, std::int32_t) {
      forEachDirection([&](int dx, int dy, int dz) {
        if (!inGrid(c, 1, dx, dy, dz)) return;
        const std::int32_t a = valuedOf(s + stepOf(dx, dy, dz));
        if (valuedBefore(a, current)) v_.lineTerms.push_back({a, -1});
      });
    });
    v_.passes = current;
  }
}

// Unresolved band samples are dropped from the valued set (they are never stored): the sample
// arrays are compacted in place and every valued index in recipes and terms renumbered.
void BandPlanner::dropUnresolved() {
  if (remaining_ == 0) return;
  const std::size_t count = v_.samples.size();
  std::vector<std::int32_t> newIndex(count, -1);
  std::size_t n = 0;
  for (std::size_t i = 0; i < count; ++i) {
    if (pass_[i] == kUnset) continue;
    newIndex[i] = std::int32_t(n);
    v_.samples[n] = v_.samples[i];
    v_.kind[n] = v_.kind[i];
    v_.source[n] = v_.source[i];
    ++n;
  }
  v_.samples.resize(n);
  v_.kind.resize(n);
  v_.source.resize(n);
  const auto renumber = [&](std::int32_t& k) {
    if (k >= 0) k = newIndex[std::size_t(k)];
  };
  for (Recipe& r : v_.recipes) renumber(r.target);
  for (GhostTerm& g : v_.ghostTerms) renumber(g.inside);
  for (ValuedSamples::LineTerm& l : v_.lineTerms) {
    renumber(l.near);
    renumber(l.far);  // -1 (a mean term) stays
  }
  for (ValuedSamples::PlaneTerm& t : v_.planeTerms) {
    renumber(t.a);
    renumber(t.b);
    renumber(t.c);
  }
}

// A band sample's source is its recipe's index.
void BandPlanner::linkRecipes() {
  for (std::size_t r = 0; r < v_.recipes.size(); ++r) v_.source[std::size_t(v_.recipes[r].target)] = std::int32_t(r);
}

}  // namespace cagebake::harmonic

namespace cagebake::harmonic {

// Sparse: every valued sample lies in a surface block (within `width` <= reach of the surface, or
// a clipped cell's corner), so each surface block is scanned with a halo of H samples: exterior
// samples within `width` of an interior one, interior samples within 2 of an exterior one (all a
// recipe can read: ghost, line, plane and mean terms read E's 2-neighbourhood, the reach pass the
// first interior sample along a ray of exterior ones and the next), and the alsoValued samples.
void BandPlanner::indexSamplesSparse(int width, const std::vector<std::int64_t>& alsoValued) {
  const BlockClasses& bc = *blocks_;
  constexpr int B = kClassBlockSide;
  const int H = std::max(width, 2), S = B + 2 * H;
  std::vector<std::int64_t> surface;
  for (std::int64_t b = 0; b < bc.blockCount(); ++b)
    if (bc.table[std::size_t(b)] >= 0) surface.push_back(b);
  std::vector<std::vector<std::int64_t>> found(surface.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, surface.size(), 8), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<std::uint8_t> in(std::size_t(S) * S * S), a(in.size()), b(in.size()), nearInterior(in.size()),
        nearExterior(in.size());
    for (std::size_t n = r.begin(); n != r.end(); ++n) {
      const std::int64_t blk = surface[n];
      const std::int64_t o[3] = {B * (blk % bc.blocks[0]) - H, B * ((blk / bc.blocks[0]) % bc.blocks[1]) - H,
                                 B * (blk / (std::int64_t(bc.blocks[0]) * bc.blocks[1])) - H};
      for (int z = 0; z < S; ++z)
        for (int y = 0; y < S; ++y)
          for (int x = 0; x < S; ++x)
            in[std::size_t(x + S * (y + S * z))] = bc.at(o[0] + x, o[1] + y, o[2] + z) != SampleClass::Outside;
      // Chebyshev dilation of `want` (1: interior, 0: exterior) by w into out, separable.
      const auto dilate = [&](std::uint8_t want, int w, std::vector<std::uint8_t>& out) {
        for (std::size_t k = 0; k < in.size(); ++k) out[k] = in[k] == want;
        const int strides[3] = {1, S, S * S};
        for (int axis = 0; axis < 3; ++axis) {
          std::vector<std::uint8_t>& tmp = (&out == &a) ? b : a;
          for (int z = 0; z < S; ++z)
            for (int y = 0; y < S; ++y)
              for (int x = 0; x < S; ++x) {
                const int c[3] = {x, y, z};
                const std::size_t k = std::size_t(x + S * (y + S * z));
                std::uint8_t v = 0;
                for (int d = std::max(-w, -c[axis]); d <= w && c[axis] + d < S && !v; ++d) v = out[k + std::size_t(d * strides[axis])];
                tmp[k] = v;
              }
          out.swap(tmp);
        }
      };
      dilate(1, width, nearInterior);
      dilate(0, 2, nearExterior);
      for (int z = H; z < H + B; ++z)
        for (int y = H; y < H + B; ++y)
          for (int x = H; x < H + B; ++x) {
            const std::int64_t i = o[0] + x, j = o[1] + y, k = o[2] + z;
            if (i >= dims_[0] || j >= dims_[1] || k >= dims_[2]) continue;
            const std::size_t q = std::size_t(x + S * (y + S * z));
            if (in[q] ? nearExterior[q] : nearInterior[q]) found[n].push_back(i + dims_[0] * (j + dims_[1] * k));
          }
    }
  });
  for (const auto& f : found) v_.samples.insert(v_.samples.end(), f.begin(), f.end());
  for (std::int64_t s : alsoValued) {
    if (s < 0 || s >= total_) throw std::invalid_argument("planValuedSamplesSparse: an alsoValued sample is outside the grid");
    v_.samples.push_back(s);
  }
  tbb::parallel_sort(v_.samples.begin(), v_.samples.end());
  v_.samples.erase(std::unique(v_.samples.begin(), v_.samples.end()), v_.samples.end());
  blockValued_.assign(bc.stored.size(), -1);
  for (std::size_t n = 0; n < v_.samples.size(); ++n) {
    const std::int64_t s = v_.samples[n];
    const std::int64_t i = s % dims_[0], j = (s / dims_[0]) % dims_[1], k = s / (dims_[0] * dims_[1]);
    const std::int32_t t = bc.table[std::size_t(bc.blockIndex(i / B, j / B, k / B))];
    if (t < 0) throw std::logic_error("planValuedSamplesSparse: a valued sample outside the surface blocks (reach too small)");
    blockValued_[std::size_t(t) * kClassBlockVolume + std::size_t(i % B + B * (j % B + B * (k % B)))] = std::int32_t(n);
  }
}

ValuedSamples planValuedSamplesSparse(const BlockClasses& classes, const std::vector<DirichletSample>& dirichlet,
                                      const std::vector<Cut>& cuts, int width, const std::vector<std::int64_t>& alsoValued,
                                      const std::vector<WallCut>* walls) {
  BandPlanner planner(classes, dirichlet, cuts, walls);
  return planner.planSparse(width, alsoValued);
}

// The band plan restricted to what the band's values need: its Band samples and the samples
// their recipes read (near the cage), renumbered; Unknown samples' source becomes their own
// index (evaluateBand fills x per valued sample). Keeps the block buffers O(surface), not
// O(volume) as the full plan (every interior sample) would.
ValuedSamples compactBand(const ValuedSamples& v) {
  using RK = ValuedSamples::RecipeKind;
  std::vector<std::int32_t> index(v.size(), -1);
  auto mark = [&](std::int32_t i) {
    if (i >= 0) index[std::size_t(i)] = 0;
  };
  for (std::size_t i = 0; i < v.size(); ++i)
    if (v.kind[i] == ValuedKind::Band) index[i] = 0;
  for (const auto& rc : v.recipes)
    for (std::int32_t t = rc.termBegin; t < rc.termEnd; ++t) {
      if (rc.kind == RK::Ghost) mark(v.ghostTerms[std::size_t(t)].inside);
      if (rc.kind == RK::Line || rc.kind == RK::Mean) {
        mark(v.lineTerms[std::size_t(t)].near);
        mark(v.lineTerms[std::size_t(t)].far);
      }
      if (rc.kind == RK::Plane) {
        mark(v.planeTerms[std::size_t(t)].a);
        mark(v.planeTerms[std::size_t(t)].b);
        mark(v.planeTerms[std::size_t(t)].c);
      }
    }
  ValuedSamples r;
  static_cast<BandCounts&>(r) = static_cast<const BandCounts&>(v);
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (index[i] < 0) continue;
    index[i] = std::int32_t(r.samples.size());
    r.samples.push_back(v.samples[i]);
    r.kind.push_back(v.kind[i]);
    r.source.push_back(v.kind[i] == ValuedKind::Unknown ? index[i] : v.source[i]);
  }
  auto at = [&](std::int32_t i) { return i < 0 ? i : index[std::size_t(i)]; };
  r.recipes = v.recipes;
  for (auto& rc : r.recipes) rc.target = at(rc.target);
  r.ghostTerms = v.ghostTerms;
  for (auto& g : r.ghostTerms) g.inside = at(g.inside);
  r.lineTerms = v.lineTerms;
  for (auto& l : r.lineTerms) {
    l.near = at(l.near);
    l.far = at(l.far);
  }
  r.planeTerms = v.planeTerms;
  for (auto& q : r.planeTerms) {
    q.a = at(q.a);
    q.b = at(q.b);
    q.c = at(q.c);
  }
  r.wallTerms = v.wallTerms;
  return r;
}

}  // namespace cagebake::harmonic
