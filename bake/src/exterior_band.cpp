// Valued samples and exterior-band extrapolation (exterior_band.h).
#include "cagebake/bake/exterior_band.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace cagebake::harmonic {
namespace {

using Recipe = ValuedSamples::Recipe;
using GhostTerm = ValuedSamples::GhostTerm;
using LineTerm = ValuedSamples::LineTerm;
using PlaneTerm = ValuedSamples::PlaneTerm;
using WallTerm = ValuedSamples::WallTerm;
using RecipeKind = ValuedSamples::RecipeKind;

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

// out[c - firstColumn] += coefficient x the value of boundary row `row` in column c, for its
// columns c in [firstColumn, firstColumn + lanes): Dirichlet samples, ghost and wall terms.
void addBoundaryRow(const BoundaryValues& values, std::int32_t row, double coefficient, std::int32_t firstColumn, int lanes,
                    double* out) {
  for (std::int64_t e = values.rowStart[std::size_t(row)]; e < values.rowStart[std::size_t(row) + 1]; ++e) {
    const std::int32_t c = values.column[std::size_t(e)];
    if (c >= firstColumn && c < firstColumn + lanes) out[c - firstColumn] += coefficient * values.value[std::size_t(e)];
  }
}

// Calls f(dx, dy, dz) for the 26 neighbour directions, z slowest (the order recipes list them).
template <class F>
void forEachDirection(F&& f) {
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dx || dy || dz) f(dx, dy, dz);
}

}  // namespace

std::size_t ValuedSamples::bytes() const {
  return samples.size() * (8 + 1 + 4) + recipes.size() * sizeof(Recipe) + ghostTerms.size() * sizeof(GhostTerm) +
         lineTerms.size() * sizeof(LineTerm) + planeTerms.size() * sizeof(PlaneTerm) + wallTerms.size() * sizeof(WallTerm);
}

ValuedSamples planValuedSamples(const LaplaceSystem& sys, const std::vector<Cut>& cuts, int width,
                                const std::vector<std::uint8_t>* alsoValued, const std::vector<WallCut>* walls) {
  const std::int64_t dims[3] = {sys.nx, sys.ny, sys.nz};
  const std::int64_t total = dims[0] * dims[1] * dims[2];
  const auto interior = [&](std::int64_t s) { return sys.classes[std::size_t(s)] != SampleClass::Outside; };

  std::vector<std::uint8_t> near(static_cast<std::size_t>(total)), tmp(static_cast<std::size_t>(total));
  for (std::int64_t s = 0; s < total; ++s) near[std::size_t(s)] = interior(s) ? 1 : 0;
  dilateAxis(near, tmp, dims, 0, width);
  dilateAxis(tmp, near, dims, 1, width);
  dilateAxis(near, tmp, dims, 2, width);
  tmp.swap(near);
  std::vector<std::uint8_t>().swap(tmp);
  if (alsoValued) {
    if (alsoValued->size() != near.size()) throw std::invalid_argument("planValuedSamples: alsoValued has the wrong size");
    for (std::size_t s = 0; s < near.size(); ++s) near[s] |= (*alsoValued)[s];
  }

  ValuedSamples v;
  std::vector<std::int32_t> valuedOf(std::size_t(total), -1);
  for (std::int64_t s = 0; s < total; ++s) {
    if (!near[std::size_t(s)]) continue;
    valuedOf[std::size_t(s)] = std::int32_t(v.samples.size());
    v.samples.push_back(s);
  }
  std::vector<std::uint8_t>().swap(near);
  const std::size_t count = v.samples.size();
  v.kind.resize(count);
  v.source.assign(count, -1);
  constexpr std::uint8_t kUnset = 255;
  std::vector<std::uint8_t> pass(count, kUnset);
  for (std::size_t i = 0; i < count; ++i) {
    const std::int64_t s = v.samples[i];
    if (sys.classes[std::size_t(s)] == SampleClass::Unknown) {
      v.kind[i] = ValuedKind::Unknown;
      v.source[i] = sys.unknownOfSample[std::size_t(s)];
      pass[i] = 0;
    } else {
      v.kind[i] = ValuedKind::Band;
    }
  }
  for (const DirichletSample& d : sys.dirichlet) {
    const std::int32_t i = valuedOf[std::size_t(d.sample)];
    v.kind[std::size_t(i)] = ValuedKind::Dirichlet;
    v.source[std::size_t(i)] = d.valueRow;
    pass[std::size_t(i)] = 0;
  }

  // Sample coordinates, and whether c + k d is still in the grid.
  const auto coordinatesOf = [&](std::int64_t s, std::int64_t c[3]) {
    c[0] = s % dims[0];
    c[1] = (s / dims[0]) % dims[1];
    c[2] = s / (dims[0] * dims[1]);
  };
  const auto inGrid = [&](const std::int64_t c[3], std::int64_t k, int dx, int dy, int dz) {
    const std::int64_t x = c[0] + k * dx, y = c[1] + k * dy, z = c[2] + k * dz;
    return x >= 0 && y >= 0 && z >= 0 && x < dims[0] && y < dims[1] && z < dims[2];
  };
  const auto stepOf = [&](int dx, int dy, int dz) { return dx + dims[0] * (dy + dims[1] * dz); };
  const std::int64_t strides[6] = {-1, 1, -dims[0], dims[0], -dims[0] * dims[1], dims[0] * dims[1]};
  // Pass 1: ghost values from the cuts whose far end is an exterior sample.
  struct Pending {
    std::int32_t band;
    GhostTerm term;
  };
  std::vector<Pending> pending;
  for (const Cut& c : cuts) {
    if (!interior(c.sample)) continue;
    const std::int64_t e = c.sample + strides[c.direction];  // in the grid: the margin keeps cuts away from its edge
    if (interior(e)) continue;
    const std::int32_t band = valuedOf[std::size_t(e)];
    if (band < 0) continue;
    pending.push_back({band, {valuedOf[std::size_t(c.sample)], c.theta, c.valueRow}});
  }
  std::stable_sort(pending.begin(), pending.end(), [](const Pending& a, const Pending& b) { return a.band < b.band; });
  // Groups of ghost terms per band sample, [begin, end) in pending; those with too little
  // weight wait for the thin-ghost pass below.
  std::vector<std::pair<std::size_t, std::size_t>> lightGhosts;
  const auto addGhost = [&](std::size_t p, std::size_t q, std::uint8_t value) {
    Recipe r{pending[p].band, std::int32_t(v.ghostTerms.size()), 0, ValuedSamples::RecipeKind::Ghost};
    for (std::size_t k = p; k < q; ++k) v.ghostTerms.push_back(pending[k].term);
    r.termEnd = std::int32_t(v.ghostTerms.size());
    v.recipes.push_back(r);
    pass[std::size_t(pending[p].band)] = value;
  };
  for (std::size_t p = 0; p < pending.size();) {
    std::size_t q = p;
    double weight = 0.0;
    for (; q < pending.size() && pending[q].band == pending[p].band; ++q) weight += pending[q].term.theta;
    if (weight >= ValuedSamples::kMinGhostWeight) addGhost(p, q, 1);
    else if (weight >= ValuedSamples::kMinThinGhostWeight) lightGhosts.push_back({p, q});
    p = q;
  }
  v.passes = 1;

  // One pass over the samples still without a value: termsFor(s, c, termBegin) appends line
  // terms for sample s at coordinates c; a sample that got any becomes a recipe of `kind`,
  // valued in pass `value` (so later samples of the same pass do not read it). Returns how many.
  std::int64_t remaining = 0;
  for (std::size_t i = 0; i < count; ++i) remaining += pass[i] == kUnset;
  const auto termCount = [&](RecipeKind kind) {
    return std::int32_t(kind == RecipeKind::Plane ? v.planeTerms.size() : v.lineTerms.size());
  };
  const auto valuePass = [&](RecipeKind kind, std::uint8_t value, auto&& termsFor) {
    std::int64_t valued = 0;
    for (std::size_t i = 0; i < count; ++i) {
      if (pass[i] != kUnset) continue;
      const std::int64_t s = v.samples[i];
      std::int64_t c[3];
      coordinatesOf(s, c);
      Recipe r{std::int32_t(i), termCount(kind), 0, kind};
      termsFor(s, c, r.termBegin);
      r.termEnd = termCount(kind);
      if (r.termEnd > r.termBegin) {
        v.recipes.push_back(r);
        pass[i] = value;
        --remaining;
        ++valued;
      }
    }
    return valued;
  };

  // Wall passes: exact boundary values of two crossings on one axis segment, extended to E.
  const auto wallPass = [&](bool oppositeOnly) {
    if (remaining == 0 || !walls || walls->empty()) return;
    std::vector<std::pair<std::int32_t, ValuedSamples::WallTerm>> found;
    for (const WallCut& w : *walls) {
      if (oppositeOnly && !w.opposite) continue;
      const std::int32_t i = valuedOf[std::size_t(w.sample)];
      if (i < 0 || pass[std::size_t(i)] != kUnset || !(w.theta2 > w.theta1)) continue;
      const double a = w.theta1 / (w.theta2 - w.theta1);
      if (a <= ValuedSamples::kMaxWallAmplification) found.push_back({i, {w.row1, w.row2, a}});
    }
    std::stable_sort(found.begin(), found.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    const std::uint8_t current = std::uint8_t(v.passes + 1);
    for (std::size_t p = 0; p < found.size();) {
      Recipe r{found[p].first, std::int32_t(v.wallTerms.size()), 0, RecipeKind::Wall};
      std::size_t q = p;
      for (; q < found.size() && found[q].first == found[p].first; ++q) v.wallTerms.push_back(found[q].second);
      r.termEnd = std::int32_t(v.wallTerms.size());
      v.recipes.push_back(r);
      pass[std::size_t(r.target)] = current;
      --remaining;
      ++v.wallBand;
      p = q;
    }
    if (!found.empty()) v.passes = current;
  };
  // Opposite-sided walls first: the line passes then extrapolate from their exact values.
  wallPass(true);

  // Line passes: linear extrapolation along the 26 directions from samples valued earlier.
  const std::uint8_t firstLine = std::uint8_t(v.passes + 1);
  for (std::uint8_t current = firstLine; current < firstLine + ValuedSamples::kMaxLinePasses && remaining > 0; ++current) {
    const std::int64_t valued = valuePass(RecipeKind::Line, current, [&](std::int64_t s, const std::int64_t* c, std::int32_t) {
      forEachDirection([&](int dx, int dy, int dz) {
        if (!inGrid(c, 2, dx, dy, dz)) return;
        const std::int64_t step = stepOf(dx, dy, dz);
        const std::int32_t a = valuedOf[std::size_t(s + step)], b = valuedOf[std::size_t(s + 2 * step)];
        if (a < 0 || b < 0 || pass[std::size_t(a)] >= current || pass[std::size_t(b)] >= current) return;
        v.lineTerms.push_back({a, b});
      });
    });
    if (valued == 0) break;
    v.passes = current;
  }
  // The other walls (clipped corners among them) only where the line passes reach nothing.
  wallPass(false);
  // Reach pass: linear extrapolation from the first two consecutive samples valued above, along
  // each direction, however far (up to kMaxReach); only the nearest directions count.
  if (remaining > 0) {
    const std::uint8_t reach = std::uint8_t(v.passes + 1);
    const auto early = [&](std::int32_t k) { return k >= 0 && pass[std::size_t(k)] < reach; };
    valuePass(RecipeKind::Line, reach, [&](std::int64_t s, const std::int64_t* c, std::int32_t termBegin) {
      int best = ValuedSamples::kMaxReach + 1;
      forEachDirection([&](int dx, int dy, int dz) {
        const std::int64_t step = stepOf(dx, dy, dz);
        for (int m = 1; m <= std::min(best, ValuedSamples::kMaxReach) && inGrid(c, m + 1, dx, dy, dz); ++m) {
          const std::int32_t a = valuedOf[std::size_t(s + m * step)];
          if (!early(a)) continue;  // walk on to the first early sample
          const std::int32_t b = valuedOf[std::size_t(s + (m + 1) * step)];
          if (early(b)) {
            if (m < best) {  // a nearer direction: drop the farther ones found so far
              best = m;
              v.lineTerms.resize(std::size_t(termBegin));
            }
            v.lineTerms.push_back({a, b, m});
          }
          return;
        }
      });
    });
    v.passes = reach;
  }
  // Thin-ghost pass: the ghost values left out of pass 1 for their small thetas, for the samples
  // nothing above reached (beside a feature thinner than half a voxel, whose inside samples are
  // all within ~0.25 voxel of its faces). A cut at theta from A amplifies A's error by 1/theta
  // at E, but a point inside the cage between A and the cut gives E a trilinear weight <= theta.
  if (remaining > 0 && !lightGhosts.empty()) {
    const std::uint8_t current = std::uint8_t(v.passes + 1);
    std::int64_t valued = 0;
    for (const auto& [p, q] : lightGhosts) {
      if (pass[std::size_t(pending[p].band)] != kUnset) continue;
      addGhost(p, q, current);
      --remaining;
      ++valued;
    }
    v.thinGhostBand = valued;
    if (valued > 0) v.passes = current;
  }
  // Plane passes: parallelogram completions over perpendicular axis pairs.
  static constexpr int kAxisStep[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
  for (int round = 0; round < ValuedSamples::kMaxPlanePasses && remaining > 0; ++round) {
    const std::uint8_t current = std::uint8_t(v.passes + 1);
    const std::int64_t valued = valuePass(RecipeKind::Plane, current, [&](std::int64_t s, const std::int64_t* c, std::int32_t) {
      const auto earlier = [&](int dx, int dy, int dz) -> std::int32_t {
        if (!inGrid(c, 1, dx, dy, dz)) return -1;
        const std::int32_t k = valuedOf[std::size_t(s + stepOf(dx, dy, dz))];
        return k >= 0 && pass[std::size_t(k)] < current ? k : -1;
      };
      for (int d1 = 0; d1 < 6; ++d1)
        for (int d2 = d1 + 1; d2 < 6; ++d2) {
          if (d1 / 2 == d2 / 2) continue;  // the same axis
          const int* p = kAxisStep[d1];
          const int* q = kAxisStep[d2];
          const std::int32_t a = earlier(p[0], p[1], p[2]), b = earlier(q[0], q[1], q[2]);
          const std::int32_t ab = earlier(p[0] + q[0], p[1] + q[1], p[2] + q[2]);
          if (a >= 0 && b >= 0 && ab >= 0) v.planeTerms.push_back({a, b, ab});
        }
    });
    v.planeBand += valued;
    if (valued == 0) break;
    v.passes = current;
  }
  // Last passes: the mean of the valued 26 neighbours.
  const std::uint8_t firstMean = std::uint8_t(v.passes + 1);
  for (std::uint8_t current = firstMean; current < firstMean + 2 && remaining > 0; ++current) {
    v.averagedBand += valuePass(RecipeKind::Mean, current, [&](std::int64_t s, const std::int64_t* c, std::int32_t) {
      forEachDirection([&](int dx, int dy, int dz) {
        if (!inGrid(c, 1, dx, dy, dz)) return;
        const std::int32_t a = valuedOf[std::size_t(s + stepOf(dx, dy, dz))];
        if (a >= 0 && pass[std::size_t(a)] < current) v.lineTerms.push_back({a, -1});
      });
    });
    v.passes = current;
  }
  v.unresolvedBand = remaining;
  v.bandSamples = std::int64_t(v.recipes.size());
  // Unresolved band samples are dropped from the valued set (they are never stored).
  if (remaining > 0) {
    std::vector<std::int32_t> newIndex(count, -1);
    std::size_t n = 0;
    for (std::size_t i = 0; i < count; ++i)
      if (pass[i] != kUnset) newIndex[i] = std::int32_t(n++);
    ValuedSamples w;
    w.samples.reserve(n);
    for (std::size_t i = 0; i < count; ++i) {
      if (newIndex[i] < 0) continue;
      w.samples.push_back(v.samples[i]);
      w.kind.push_back(v.kind[i]);
      w.source.push_back(v.source[i]);
    }
    for (Recipe r : v.recipes) {
      r.target = newIndex[std::size_t(r.target)];
      w.source[std::size_t(r.target)] = std::int32_t(w.recipes.size());
      w.recipes.push_back(r);
    }
    for (GhostTerm g : v.ghostTerms) {
      g.inside = newIndex[std::size_t(g.inside)];
      w.ghostTerms.push_back(g);
    }
    for (LineTerm l : v.lineTerms)
      w.lineTerms.push_back({newIndex[std::size_t(l.near)], l.far < 0 ? -1 : newIndex[std::size_t(l.far)], l.steps});
    for (PlaneTerm t : v.planeTerms)
      w.planeTerms.push_back({newIndex[std::size_t(t.a)], newIndex[std::size_t(t.b)], newIndex[std::size_t(t.c)]});
    w.planeBand = v.planeBand;
    w.thinGhostBand = v.thinGhostBand;
    w.wallTerms = v.wallTerms;
    w.wallBand = v.wallBand;
    w.bandSamples = v.bandSamples;
    w.averagedBand = v.averagedBand;
    w.unresolvedBand = v.unresolvedBand;
    w.passes = v.passes;
    return w;
  }
  for (std::size_t r = 0; r < v.recipes.size(); ++r) v.source[std::size_t(v.recipes[r].target)] = std::int32_t(r);
  return v;
}

void ValuedSamples::evaluate(const LaplaceSystem& sys, const BoundaryValues& values, std::int32_t firstColumn, int lanes,
                             const double* x, double* out) const {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, samples.size(), 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      double* o = out + i * std::size_t(lanes);
      if (kind[i] == ValuedKind::Unknown) {
        std::memcpy(o, x + std::size_t(source[i]) * std::size_t(lanes), sizeof(double) * std::size_t(lanes));
      } else if (kind[i] == ValuedKind::Dirichlet) {
        std::fill(o, o + lanes, 0.0);
        addBoundaryRow(values, source[i], 1.0, firstColumn, lanes, o);
      }
    }
  });
  // Band recipes in order: each reads only interior samples and recipes of earlier passes.
  for (const Recipe& rc : recipes) {
    double* o = out + std::size_t(rc.target) * std::size_t(lanes);
    std::fill(o, o + lanes, 0.0);
    if (rc.kind == RecipeKind::Ghost) {
      double weight = 0.0;
      for (std::int32_t t = rc.termBegin; t < rc.termEnd; ++t) {
        const GhostTerm& g = ghostTerms[std::size_t(t)];
        const double* a = out + std::size_t(g.inside) * std::size_t(lanes);
        // theta * ghost = theta u_A + (g - u_A)
        for (int l = 0; l < lanes; ++l) o[l] += (g.theta - 1.0) * a[l];
        addBoundaryRow(values, g.row, 1.0, firstColumn, lanes, o);
        weight += g.theta;
      }
      for (int l = 0; l < lanes; ++l) o[l] /= weight;
    } else if (rc.kind == RecipeKind::Wall) {
      for (std::int32_t t = rc.termBegin; t < rc.termEnd; ++t) {
        const WallTerm& term = wallTerms[std::size_t(t)];
        addBoundaryRow(values, term.row1, 1.0 + term.a, firstColumn, lanes, o);
        addBoundaryRow(values, term.row2, -term.a, firstColumn, lanes, o);
      }
      const double inv = 1.0 / double(rc.termEnd - rc.termBegin);
      for (int l = 0; l < lanes; ++l) o[l] *= inv;
    } else if (rc.kind == RecipeKind::Plane) {
      for (std::int32_t t = rc.termBegin; t < rc.termEnd; ++t) {
        const PlaneTerm& term = planeTerms[std::size_t(t)];
        const double* a = out + std::size_t(term.a) * std::size_t(lanes);
        const double* b = out + std::size_t(term.b) * std::size_t(lanes);
        const double* c = out + std::size_t(term.c) * std::size_t(lanes);
        for (int l = 0; l < lanes; ++l) o[l] += a[l] + b[l] - c[l];
      }
      const double inv = 1.0 / double(rc.termEnd - rc.termBegin);
      for (int l = 0; l < lanes; ++l) o[l] *= inv;
    } else if (rc.kind == RecipeKind::Mean) {
      for (std::int32_t t = rc.termBegin; t < rc.termEnd; ++t) {
        const double* a = out + std::size_t(lineTerms[std::size_t(t)].near) * std::size_t(lanes);
        for (int l = 0; l < lanes; ++l) o[l] += a[l];
      }
      const double inv = 1.0 / double(rc.termEnd - rc.termBegin);
      for (int l = 0; l < lanes; ++l) o[l] *= inv;
    } else {
      for (std::int32_t t = rc.termBegin; t < rc.termEnd; ++t) {
        const LineTerm& term = lineTerms[std::size_t(t)];
        const double* a = out + std::size_t(term.near) * std::size_t(lanes);
        const double* b = out + std::size_t(term.far) * std::size_t(lanes);
        const double m = double(term.steps);
        for (int l = 0; l < lanes; ++l) o[l] += (m + 1.0) * a[l] - m * b[l];
      }
      const double inv = 1.0 / double(rc.termEnd - rc.termBegin);
      for (int l = 0; l < lanes; ++l) o[l] *= inv;
    }
  }
}

}  // namespace cagebake::harmonic
