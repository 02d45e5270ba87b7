// Assembly of the symmetric second-order Dirichlet Laplace system (see laplace_system.h).
#include "cagebake/bake/laplace_system.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace cagebake::harmonic {
namespace {

std::string sampleName(std::int64_t s, std::int32_t nx, std::int32_t ny) {
  if (nx <= 0 || ny <= 0) return std::to_string(s);
  const auto c = SampleIndex(nx, ny, 1).ijk(s);
  return std::to_string(s) + " (" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " + std::to_string(c[2]) + ")";
}

// Neighbour sample of s in direction d, or -1 beyond the grid.
inline std::int64_t neighbourSample(std::int64_t s, int d, std::int32_t nx, std::int32_t ny, std::int32_t nz) {
  const std::int64_t sxy = std::int64_t(nx) * ny;
  const auto [x, y, z] = SampleIndex(nx, ny, nz).ijk(s);
  switch (d) {
    case 0: return x > 0 ? s - 1 : -1;
    case 1: return x + 1 < nx ? s + 1 : -1;
    case 2: return y > 0 ? s - nx : -1;
    case 3: return y + 1 < ny ? s + nx : -1;
    case 4: return z > 0 ? s - sxy : -1;
    default: return z + 1 < nz ? s + sxy : -1;
  }
}

}  // namespace

std::int32_t BoundaryValues::addRow(const std::int32_t* columnsOf, const double* valuesOf, int count) {
  for (int k = 0; k < count; ++k) {
    if (columnsOf[k] < 0 || columnsOf[k] >= columns)
      throw std::invalid_argument("BoundaryValues::addRow: column " + std::to_string(columnsOf[k]) + " outside [0, " +
                                  std::to_string(columns) + ")");
    column.push_back(columnsOf[k]);
    value.push_back(valuesOf[k]);
  }
  rowStart.push_back(static_cast<std::int64_t>(column.size()));
  return rows() - 1;
}

BoundaryValues BoundaryValues::dense(std::int32_t rows, std::int32_t columns, const double* data) {
  BoundaryValues t;
  t.columns = columns;
  t.rowStart.reserve(std::size_t(rows) + 1);
  t.column.reserve(std::size_t(rows) * columns);
  t.value.reserve(std::size_t(rows) * columns);
  for (std::int32_t r = 0; r < rows; ++r) {
    for (std::int32_t c = 0; c < columns; ++c) {
      t.column.push_back(c);
      t.value.push_back(data[std::size_t(r) * columns + c]);
    }
    t.rowStart.push_back(static_cast<std::int64_t>(t.column.size()));
  }
  return t;
}

LaplaceSystem buildLaplaceSystem(const LaplaceSystemInput& in) {
  if (in.nx <= 0 || in.ny <= 0 || in.nz <= 0) throw std::invalid_argument("buildLaplaceSystem: empty grid");
  const std::int64_t sampleCount = std::int64_t(in.nx) * in.ny * in.nz;
  if (static_cast<std::int64_t>(in.classes.size()) != sampleCount)
    throw std::invalid_argument("buildLaplaceSystem: classes has " + std::to_string(in.classes.size()) +
                                " entries, the grid " + std::to_string(sampleCount));
  const auto name = [&](std::int64_t s) { return sampleName(s, in.nx, in.ny); };

  LaplaceSystem sys;
  sys.nx = in.nx;
  sys.ny = in.ny;
  sys.nz = in.nz;
  sys.classes = in.classes;

  // 1. Validate cuts; sort the ones on Unknown samples by (sample, direction, theta).
  std::vector<std::int32_t> order;
  order.reserve(in.cuts.size());
  for (std::size_t c = 0; c < in.cuts.size(); ++c) {
    const Cut& cut = in.cuts[c];
    if (cut.sample < 0 || cut.sample >= sampleCount)
      throw std::invalid_argument("buildLaplaceSystem: cut " + std::to_string(c) + " names sample " +
                                  std::to_string(cut.sample) + " outside the grid");
    if (cut.direction < 0 || cut.direction >= kDirections)
      throw std::invalid_argument("buildLaplaceSystem: cut at sample " + name(cut.sample) + " has direction " +
                                  std::to_string(cut.direction));
    if (!(cut.theta >= 0.0 && cut.theta <= 1.0))
      throw std::invalid_argument("buildLaplaceSystem: cut at sample " + name(cut.sample) + " has theta " +
                                  std::to_string(cut.theta) + " outside [0, 1]");
    if (cut.valueRow < 0)
      throw std::invalid_argument("buildLaplaceSystem: cut at sample " + name(cut.sample) + " has a negative value row");
    if (in.classes[cut.sample] == SampleClass::Unknown) order.push_back(static_cast<std::int32_t>(c));
    else ++sys.ignoredCuts;
  }
  std::sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
    const Cut& ca = in.cuts[a];
    const Cut& cb = in.cuts[b];
    if (ca.sample != cb.sample) return ca.sample < cb.sample;
    if (ca.direction != cb.direction) return ca.direction < cb.direction;
    if (ca.theta != cb.theta) return ca.theta < cb.theta;
    return a < b;
  });

  // 2. Tiny-theta rule, before indexing: promote samples to Dirichlet.
  std::vector<DirichletSample> dirichlet = in.dirichlet;
  for (std::size_t k = 0; k < order.size();) {
    const std::int64_t s = in.cuts[order[k]].sample;
    std::size_t end = k;
    std::int32_t best = order[k];
    while (end < order.size() && in.cuts[order[end]].sample == s) {
      if (in.cuts[order[end]].theta < in.cuts[best].theta) best = order[end];
      ++end;
    }
    if (in.cuts[best].theta < in.tinyTheta) {
      sys.classes[s] = SampleClass::Dirichlet;
      sys.promotedSamples.push_back(s);
      dirichlet.push_back({s, in.cuts[best].valueRow});
    }
    k = end;
  }

  // 3. Dirichlet values: exactly one per Dirichlet sample.
  std::sort(dirichlet.begin(), dirichlet.end(),
            [](const DirichletSample& a, const DirichletSample& b) { return a.sample < b.sample; });
  std::int64_t dirichletClassCount = 0;
  for (std::int64_t s = 0; s < sampleCount; ++s) dirichletClassCount += sys.classes[s] == SampleClass::Dirichlet;
  for (std::size_t k = 0; k < dirichlet.size(); ++k) {
    const DirichletSample& d = dirichlet[k];
    if (d.sample < 0 || d.sample >= sampleCount)
      throw std::invalid_argument("buildLaplaceSystem: Dirichlet value for sample " + std::to_string(d.sample) +
                                  " outside the grid");
    if (sys.classes[d.sample] != SampleClass::Dirichlet)
      throw std::invalid_argument("buildLaplaceSystem: Dirichlet value for sample " + name(d.sample) +
                                  ", which is not a Dirichlet sample");
    if (k > 0 && dirichlet[k - 1].sample == d.sample)
      throw std::invalid_argument("buildLaplaceSystem: two Dirichlet values for sample " + name(d.sample));
    if (d.valueRow < 0)
      throw std::invalid_argument("buildLaplaceSystem: Dirichlet sample " + name(d.sample) + " has a negative value row");
  }
  if (static_cast<std::int64_t>(dirichlet.size()) != dirichletClassCount)
    throw std::invalid_argument("buildLaplaceSystem: " + std::to_string(dirichletClassCount) + " Dirichlet samples but " +
                                std::to_string(dirichlet.size()) + " Dirichlet values");
  sys.dirichlet = std::move(dirichlet);
  const auto dirichletRow = [&](std::int64_t s) {
    auto it = std::lower_bound(sys.dirichlet.begin(), sys.dirichlet.end(), s,
                               [](const DirichletSample& d, std::int64_t v) { return d.sample < v; });
    return it->valueRow;  // exists: validated above
  };

  // 4. Index the unknowns in sample order.
  sys.unknownOfSample.assign(std::size_t(sampleCount), -1);
  for (std::int64_t s = 0; s < sampleCount; ++s) {
    if (sys.classes[s] != SampleClass::Unknown) continue;
    if (sys.unknownCount == std::numeric_limits<std::int32_t>::max())
      throw std::invalid_argument("buildLaplaceSystem: more than 2^31 - 1 unknowns");
    sys.unknownOfSample[s] = sys.unknownCount++;
    sys.sampleOfUnknown.push_back(s);
  }
  const std::int32_t n = sys.unknownCount;

  // 5. The effective cut per (unknown, direction): the smallest theta.
  std::vector<std::int32_t> cutOf(std::size_t(n) * kDirections, -1);
  for (std::int32_t c : order) {
    const Cut& cut = in.cuts[c];
    const std::int32_t i = sys.unknownOfSample[cut.sample];
    if (i < 0) {  // promoted: its cuts are dropped
      ++sys.ignoredCuts;
      continue;
    }
    std::int32_t& slot = cutOf[std::size_t(i) * kDirections + cut.direction];
    if (slot < 0) slot = c;  // sorted by theta: the first is the smallest
    else ++sys.ignoredCuts;
  }

  // 6. Rows.
  sys.neighbours.assign(std::size_t(n) * kDirections, -1);
  sys.diagonal.assign(std::size_t(n), 0.0);
  sys.termStart.assign(std::size_t(n) + 1, 0);
  sys.termRow.reserve(std::size_t(n) / 4);
  sys.termWeight.reserve(std::size_t(n) / 4);
  for (std::int32_t i = 0; i < n; ++i) {
    const std::int64_t s = sys.sampleOfUnknown[i];
    double diag = 0.0;
    for (int d = 0; d < kDirections; ++d) {
      const std::int32_t c = cutOf[std::size_t(i) * kDirections + d];
      if (c >= 0) {
        const double w = 1.0 / in.cuts[c].theta;  // theta >= tinyTheta > 0 here
        diag += w;
        sys.termRow.push_back(in.cuts[c].valueRow);
        sys.termWeight.push_back(w);
        ++sys.cutCount;
        continue;
      }
      const std::int64_t t = neighbourSample(s, d, in.nx, in.ny, in.nz);
      const SampleClass cls = t < 0 ? SampleClass::Outside : sys.classes[t];
      if (cls == SampleClass::Outside)
        throw std::invalid_argument("buildLaplaceSystem: Unknown sample " + name(s) +
                                    " has an Outside neighbour (or the grid's edge) in direction " + std::to_string(d) +
                                    " and no cut on that segment");
      diag += 1.0;
      if (cls == SampleClass::Dirichlet) {
        sys.termRow.push_back(dirichletRow(t));
        sys.termWeight.push_back(1.0);
        continue;
      }
      const std::int32_t j = sys.unknownOfSample[t];
      if (cutOf[std::size_t(j) * kDirections + (d ^ 1)] >= 0)
        throw std::invalid_argument("buildLaplaceSystem: the segment from sample " + name(t) + " to sample " + name(s) +
                                    " is cut from one end only (cuts must be given from both Unknown ends)");
      sys.neighbours[std::size_t(i) * kDirections + d] = j;
    }
    sys.diagonal[i] = diag;
    sys.termStart[std::size_t(i) + 1] = static_cast<std::int64_t>(sys.termRow.size());
  }
  return sys;
}

void LaplaceSystem::assembleRhs(const BoundaryValues& values, std::int32_t firstColumn, int lanes, double* b) const {
  const std::int32_t rows = values.rows();
  for (std::int32_t r : termRow)
    if (r >= rows)
      throw std::invalid_argument("LaplaceSystem::assembleRhs: value row " + std::to_string(r) + " but the table has " +
                                  std::to_string(rows) + " rows");
  const std::int32_t lastColumn = firstColumn + lanes;
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, unknownCount, 1024), [&](const tbb::blocked_range<std::int32_t>& rg) {
    for (std::int32_t i = rg.begin(); i < rg.end(); ++i) {
      double* bi = b + std::size_t(i) * lanes;
      std::fill(bi, bi + lanes, 0.0);
      for (std::int64_t t = termStart[i]; t < termStart[std::size_t(i) + 1]; ++t) {
        const std::int32_t row = termRow[t];
        const double w = termWeight[t];
        for (std::int64_t e = values.rowStart[row]; e < values.rowStart[std::size_t(row) + 1]; ++e) {
          const std::int32_t c = values.column[e];
          if (c >= firstColumn && c < lastColumn) bi[c - firstColumn] += w * values.value[e];
        }
      }
    }
  });
}

void LaplaceSystem::multiply(const double* x, double* y, int lanes) const {
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, unknownCount, 1024), [&](const tbb::blocked_range<std::int32_t>& rg) {
    for (std::int32_t i = rg.begin(); i < rg.end(); ++i) {
      double* yi = y + std::size_t(i) * lanes;
      const double* xi = x + std::size_t(i) * lanes;
      for (int l = 0; l < lanes; ++l) yi[l] = diagonal[i] * xi[l];
      for (int d = 0; d < kDirections; ++d) {
        const std::int32_t j = neighbours[std::size_t(i) * kDirections + d];
        if (j < 0) continue;
        const double* xj = x + std::size_t(j) * lanes;
        for (int l = 0; l < lanes; ++l) yi[l] -= xj[l];
      }
    }
  });
}

void LaplaceSystem::coordinates(std::int32_t i, std::int32_t& x, std::int32_t& y, std::int32_t& z) const {
  const auto c = index().ijk(sampleOfUnknown[i]);
  x = static_cast<std::int32_t>(c[0]);
  y = static_cast<std::int32_t>(c[1]);
  z = static_cast<std::int32_t>(c[2]);
}

}  // namespace cagebake::harmonic
