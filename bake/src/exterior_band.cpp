// Valued samples and exterior-band extrapolation (exterior_band.h).
#include "cagebake/bake/exterior_band.h"

#include "band_planner.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>

namespace cagebake::harmonic {
namespace {

using Recipe = ValuedSamples::Recipe;
using GhostTerm = ValuedSamples::GhostTerm;
using LineTerm = ValuedSamples::LineTerm;
using PlaneTerm = ValuedSamples::PlaneTerm;
using WallTerm = ValuedSamples::WallTerm;
using RecipeKind = ValuedSamples::RecipeKind;

// out[c - firstColumn] += coefficient x the value of boundary row `row` in column c, for its
// columns c in [firstColumn, firstColumn + lanes): Dirichlet samples, ghost and wall terms.
void addBoundaryRow(const BoundaryValues& values, std::int32_t row, double coefficient, std::int32_t firstColumn, int lanes,
                    double* out) {
  for (std::int64_t e = values.rowStart[std::size_t(row)]; e < values.rowStart[std::size_t(row) + 1]; ++e) {
    const std::int32_t c = values.column[std::size_t(e)];
    if (c >= firstColumn && c < firstColumn + lanes) out[c - firstColumn] += coefficient * values.value[std::size_t(e)];
  }
}

}  // namespace

std::size_t ValuedSamples::bytes() const {
  return samples.size() * (8 + 1 + 4) + recipes.size() * sizeof(Recipe) + ghostTerms.size() * sizeof(GhostTerm) +
         lineTerms.size() * sizeof(LineTerm) + planeTerms.size() * sizeof(PlaneTerm) + wallTerms.size() * sizeof(WallTerm);
}

ValuedSamples planValuedSamples(const LaplaceSystem& sys, const std::vector<Cut>& cuts, int width,
                                const std::vector<std::uint8_t>* alsoValued, const std::vector<WallCut>* walls) {
  return BandPlanner(sys, cuts, walls).plan(width, alsoValued);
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
