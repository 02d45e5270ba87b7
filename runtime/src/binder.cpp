// Binding points to a harmonic bake (binder.h): trilinear sampling of the flat sample table.
#include "cagebake/runtime/binder.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/number_text.h"
#include "cagebake/grids/triangle_geometry.h"
#include "cagebake/runtime/influence_limit.h"
#include "surface_blend.h"

namespace cagebake {
namespace {

// The trilinear cell of a point: corner c = (dx, dy, dz) = (c & 1, (c >> 1) & 1, c >> 2) is
// sample base + (dx, dy, dz) with weight t[c]. False when the point is off the grid by more than
// a voxel (no corner is a sample).
struct Cell {
  std::int32_t base[3];
  double t[8];
};


Vec3 indexPosition(const BakeGridLayout& L, const Vec3& x) {
  return {(x.x - L.origin.x) / L.voxelSize, (x.y - L.origin.y) / L.voxelSize, (x.z - L.origin.z) / L.voxelSize};
}

bool makeCell(const BakeGridLayout& L, const Vec3& x, Cell& cell) {
  const double u[3] = {(x.x - L.origin.x) / L.voxelSize, (x.y - L.origin.y) / L.voxelSize,
                       (x.z - L.origin.z) / L.voxelSize};
  double f[3];
  for (int a = 0; a < 3; ++a) {
    if (!(u[a] > -1.0 && u[a] < double(L.dims[std::size_t(a)]))) return false;
    const double b = std::floor(u[a]);
    cell.base[a] = std::int32_t(b);
    f[a] = u[a] - b;
  }
  for (int c = 0; c < 8; ++c) {
    const double tx = (c & 1) ? f[0] : 1.0 - f[0];
    const double ty = (c & 2) ? f[1] : 1.0 - f[1];
    const double tz = (c & 4) ? f[2] : 1.0 - f[2];
    cell.t[c] = tx * ty * tz;
  }
  return true;
}

double cellSdf(const BakeSamples& s, const Cell& cell) {
  double sdf = 0.0;
  for (int c = 0; c < 8; ++c)
    if (cell.t[c] > 0.0)
      sdf += cell.t[c] * double(s.sdfAt(cell.base[0] + (c & 1), cell.base[1] + ((c >> 1) & 1), cell.base[2] + (c >> 2)));
  return sdf;
}

// Keeps the entries of dense[0 .. count) that pass the threshold and the influence limit and
// writes them, renormalised, to cols/vals. Returns how many were written.
std::size_t sparsify(const double* dense, std::size_t count, double threshold, int maxInfluences,
                     std::uint32_t* scratch, std::uint32_t* cols, double* vals) {
  double sum = 0.0;
  for (std::size_t i = 0; i < count; ++i) sum += dense[i];
  const double limit = threshold * std::fabs(sum);
  std::size_t n = 0;
  for (std::size_t i = 0; i < count; ++i)
    if (dense[i] != 0.0 && std::fabs(dense[i]) >= limit) scratch[n++] = std::uint32_t(i);
  if (maxInfluences > 0 && n > std::size_t(maxInfluences)) {
    const auto larger = [dense](std::uint32_t a, std::uint32_t b) {
      const double fa = std::fabs(dense[a]), fb = std::fabs(dense[b]);
      return fa > fb || (fa == fb && a < b);
    };
    std::nth_element(scratch, scratch + maxInfluences - 1, scratch + n, larger);
    n = std::size_t(maxInfluences);
    std::sort(scratch, scratch + n);
  }
  double kept = 0.0;
  for (std::size_t k = 0; k < n; ++k) kept += dense[scratch[k]];
  if (!(kept != 0.0) || !std::isfinite(kept)) kept = 1.0;  // nothing sensible to normalise by
  for (std::size_t k = 0; k < n; ++k) {
    cols[k] = scratch[k];
    vals[k] = dense[scratch[k]] / kept;
  }
  return n;
}


// Inside the bake's cage (winding number >= 1/2). A cell the cage surface does not touch lies
// on one side of it, the side of its corners, whose sign in cage.sdf is the bake's exact
// classification: one lookup. In a cell the surface may touch (x within about a voxel of the
// surface) the winding number of the stored rest cage decides. (cage.sdf's magnitudes are not
// used: near the surface they are OpenVDB's, off by up to a few times the distance.)
bool classifyInside(const HarmonicBakeFile& bake, bool onGrid, const Cell& cell, const Vec3& x, bool& exact,
                    std::vector<std::array<double, 4>>& scratch) {
  exact = false;
  if (!onGrid) return false;  // more than a voxel off the grid, whose margin is outside
  const BakeSamples& s = bake.samples();
  if (!s.cellCutAt(cell.base[0], cell.base[1], cell.base[2])) return s.sdfAt(cell.base[0], cell.base[1], cell.base[2]) < 0.0f;
  exact = true;
  return windingNumber(bake.metadata().cageVertices, bake.metadata().cageTriangles, x, scratch) >= 0.5;
}

std::string formatPoint(const Vec3& x) {
  return "(" + formatDouble(x.x, 9) + ", " + formatDouble(x.y, 9) + ", " + formatDouble(x.z, 9) + ")";
}

struct ChunkOut {
  std::vector<std::uint32_t> counts;
  std::vector<std::uint32_t> columns;
  std::vector<double> values;
  std::vector<std::uint8_t> flags;
  std::vector<std::uint32_t> outside;
  std::size_t nearSurface = 0, missingCorners = 0, exactTests = 0, blendCapped = 0;
};

constexpr std::size_t kChunk = 256;

}  // namespace

bool insideBakeCage(const HarmonicBakeFile& bake, const Vec3& x) {
  Cell cell;
  const bool onGrid = makeCell(bake.layout(), x, cell);
  bool exact = false;
  std::vector<std::array<double, 4>> scratch;
  return classifyInside(bake, onGrid, cell, x, exact, scratch);
}

double bakeWindingNumber(const HarmonicBakeFile& bake, const Vec3& x) {
  std::vector<std::array<double, 4>> scratch;
  return windingNumber(bake.metadata().cageVertices, bake.metadata().cageTriangles, x, scratch);
}

double bakeSignedDistance(const BakeSamples& samples, const Vec3& x) {
  Cell cell;
  if (!makeCell(samples.layout, x, cell)) return double(samples.outsideSdf);
  return cellSdf(samples, cell);
}

double sampleBakeWeights(const BakeSamples& samples, const Vec3& x, double* out) {
  const std::size_t V = samples.vertexCount;
  std::fill(out, out + V, 0.0);
  // Version 2: a coarse level's cell when the runtime rule picks one (bake_levels.h).
  if (!samples.coarseLevels.empty()) {
    int level = -1;
    const double present = addBakeWeights(samples, x, 1.0, out, &level);
    if (level >= 0) return present;
    std::fill(out, out + V, 0.0);  // no level qualifies: level 0's valued corners, as version 1
  }
  Cell cell;
  if (!makeCell(samples.layout, x, cell)) return 0.0;
  double present = 0.0;
  for (int c = 0; c < 8; ++c) {
    if (!(cell.t[c] > 0.0)) continue;
    const std::int64_t row = samples.rowAt(cell.base[0] + (c & 1), cell.base[1] + ((c >> 1) & 1), cell.base[2] + (c >> 2));
    if (row < 0) continue;
    const double t = cell.t[c];
    const float* w = samples.weights(row);
    for (std::size_t i = 0; i < V; ++i) out[i] += t * double(w[i]);
    present += t;
  }
  return present;
}

void appendSparsifiedRow(const double* dense, std::size_t count, double threshold, int maxInfluences,
                         SparseRows& rows, std::uint32_t* scratch) {
  const std::size_t at = rows.values.size();
  rows.columns.resize(at + count);
  rows.values.resize(at + count);
  const std::size_t n = sparsify(dense, count, threshold, maxInfluences, scratch, rows.columns.data() + at,
                                 rows.values.data() + at);
  rows.columns.resize(at + n);
  rows.values.resize(at + n);
  rows.offsets.push_back(rows.offsets.back() + n);
}

SparseRows spliceRows(const SparseRows& base, const std::vector<std::uint32_t>& points, const SparseRows& replacement) {
  if (replacement.rows() != points.size()) throw std::invalid_argument("spliceRows: one replacement row per point");
  SparseRows out;
  out.offsets.reserve(base.offsets.size());
  std::size_t next = 0;
  for (std::size_t p = 0; p < base.rows(); ++p) {
    const SparseRows* from = &base;
    std::size_t row = p;
    if (next < points.size() && points[next] == p) {
      from = &replacement;
      row = next++;
    }
    for (auto k = from->offsets[row]; k < from->offsets[row + 1]; ++k) {
      out.columns.push_back(from->columns[k]);
      out.values.push_back(from->values[k]);
    }
    out.offsets.push_back(out.values.size());
  }
  if (next != points.size()) throw std::invalid_argument("spliceRows: point indices must be increasing and in range");
  return out;
}

HarmonicBinding bindHarmonicPoints(const HarmonicBakeFile& bake, const std::vector<Vec3>& points,
                                   const HarmonicBindOptions& options, HarmonicBindReport* report) {
  const auto start = std::chrono::steady_clock::now();
  const BakeSamples& s = bake.samples();
  const BakeGridLayout& L = s.layout;
  const std::size_t V = s.vertexCount, P = points.size();
  if (options.maxInfluences < 0) throw std::invalid_argument("maxInfluences must be >= 0");
  if (!(options.threshold >= 0.0 && options.threshold < 1.0)) throw std::invalid_argument("threshold must be in [0, 1)");
  for (std::size_t p = 0; p < P; ++p)
    if (!isFinite(points[p]))
      throw Error(ExitCode::DataError, options.pointsName, "model point " + std::to_string(p) + " is not finite");
  const std::size_t width = options.maxInfluences > 0 ? std::min<std::size_t>(V, std::size_t(options.maxInfluences)) : V;

  const detail::CageSurfaceIndex surface(L, bake.metadata().cageVertices, bake.metadata().cageTriangles);
  // --max-influences with the fit (influence_limit.h): the thresholded row, then its K weights.
  const bool fitInfluences = options.maxInfluences > 0 && options.influenceChoice == InfluenceChoice::Fit;
  const double cageDiagonal = referencedBounds(bake.metadata().cageVertices, bake.metadata().cageTriangles).diagonal();
  const std::size_t chunks = (P + kChunk - 1) / kChunk;
  std::vector<ChunkOut> out(chunks);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<double> acc(V);
    std::vector<std::uint32_t> scratch(V), cols(V);
    std::vector<double> vals(V);
    std::vector<std::array<double, 4>> windingScratch;
    InfluenceLimitWorkspace limitWorkspace;
    for (std::size_t chunk = r.begin(); chunk != r.end(); ++chunk) {
      ChunkOut& o = out[chunk];
      const std::size_t begin = chunk * kChunk, end = std::min(P, begin + kChunk);
      o.counts.reserve(end - begin);
      o.flags.reserve(end - begin);
      o.columns.reserve((end - begin) * width);
      o.values.reserve((end - begin) * width);
      for (std::size_t p = begin; p < end; ++p) {
        const Vec3& x = points[p];
        Cell cell;
        const bool onGrid = makeCell(L, x, cell);
        bool exact = false;
        const bool inside = classifyInside(bake, onGrid, cell, x, exact, windingScratch);
        if (exact) ++o.exactTests;
        std::uint8_t flag = kPointInside;
        bool haveRow = true;
        if (inside) {
          std::fill(acc.begin(), acc.end(), 0.0);
          detail::SurfacePoint closest;
          if (surface.closest(x, closest)) {
            // Within delta of the cage: exact hats at the surface, blended inwards.
            flag = kPointNearSurface;
            ++o.nearSurface;
            if (!detail::addNearSurfaceWeights(s, surface, x, closest, acc.data())) ++o.blendCapped;
          } else if (addBakeWeights(s, x, 1.0, acc.data()) < 1.0 - 1e-9) {  // version 1: detail::addTrilinearWeights
            // At least delta deep every corner is an interior sample; kept for damaged or
            // inconsistent bakes: the valued corners renormalised, else the nearest inside sample.
            ++o.missingCorners;
            if (std::all_of(acc.begin(), acc.end(), [](double v) { return v == 0.0; })) {
              const float* w = s.weights(s.nearestInsideRow(indexPosition(L, x)));
              for (std::size_t i = 0; i < V; ++i) acc[i] = double(w[i]);
            }
          }
        } else {
          o.outside.push_back(std::uint32_t(p));
          flag = kPointExtended;
          if (options.outside == OutsidePolicy::Nearest) {
            const std::int64_t row = s.nearestInsideRow(indexPosition(L, x));
            const float* w = s.weights(row);
            for (std::size_t i = 0; i < V; ++i) acc[i] = double(w[i]);
          } else {
            haveRow = false;  // Defer: the caller fills it; Error: reported below
          }
        }
        std::size_t n = 0;
        if (haveRow) n = sparsify(acc.data(), V, options.threshold, fitInfluences ? 0 : options.maxInfluences, scratch.data(), cols.data(), vals.data());
        if (fitInfluences)
          n = limitRowInfluences(bake.metadata().cageVertices, cageDiagonal, x, cols.data(), vals.data(), n,
                                 options.maxInfluences, InfluenceChoice::Fit, cols.data(), vals.data(), limitWorkspace);
        o.counts.push_back(std::uint32_t(n));
        o.columns.insert(o.columns.end(), cols.begin(), cols.begin() + std::ptrdiff_t(n));
        o.values.insert(o.values.end(), vals.begin(), vals.begin() + std::ptrdiff_t(n));
        o.flags.push_back(flag);
      }
      if (options.progress) options.progress->fetch_add(end - begin, std::memory_order_relaxed);
    }
  });

  HarmonicBinding b;
  HarmonicBindReport rep;
  rep.points = P;
  std::size_t nnz = 0;
  for (const ChunkOut& o : out) nnz += o.values.size();
  b.weights.offsets.reserve(P + 1);
  b.weights.columns.reserve(nnz);
  b.weights.values.reserve(nnz);
  b.flags.reserve(P);
  for (const ChunkOut& o : out) {
    for (std::uint32_t n : o.counts) b.weights.offsets.push_back(b.weights.offsets.back() + n);
    b.weights.columns.insert(b.weights.columns.end(), o.columns.begin(), o.columns.end());
    b.weights.values.insert(b.weights.values.end(), o.values.begin(), o.values.end());
    b.flags.insert(b.flags.end(), o.flags.begin(), o.flags.end());
    b.outsidePoints.insert(b.outsidePoints.end(), o.outside.begin(), o.outside.end());
    rep.nearSurface += o.nearSurface;
    rep.missingCorners += o.missingCorners;
    rep.exactTests += o.exactTests;
    rep.blendCapped += o.blendCapped;
  }
  rep.outside = b.outsidePoints.size();
  if (rep.outside) rep.firstOutside = b.outsidePoints.front();
  if (options.outside == OutsidePolicy::Error && rep.outside) {
    const std::size_t p = rep.firstOutside;
    throw Error(ExitCode::DataError, options.pointsName,
                "model point " + std::to_string(p) + " " + formatPoint(points[p]) + " is outside the cage of " +
                    (options.bakeName.empty() ? bake.path() : options.bakeName) + " (" + std::to_string(rep.outside) +
                    " points are)",
                "fix the cage or bind with --outside nearest or --outside mvc");
  }
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (report) *report = rep;
  return b;
}

BoundWeights bindHarmonic(const HarmonicBakeFile& bake, PolygonMesh model, const HarmonicBindOptions& options,
                          HarmonicBindReport* report) {
  HarmonicBinding b = bindHarmonicPoints(bake, model.points, options, report);
  BoundWeights w;
  w.method = WeightMethod::Harmonic;
  w.cageVertices = bake.metadata().cageVertices;
  w.cageTriangles = bake.metadata().cageTriangles;
  w.cageFingerprint = bake.metadata().cageFingerprint;
  w.model = std::move(model);
  w.vertexWeights = std::move(b.weights);
  w.faceWeights.offsets.assign(w.model.points.size() + 1, 0);
  w.pointFlags = std::move(b.flags);
  return w;
}

}  // namespace cagebake
