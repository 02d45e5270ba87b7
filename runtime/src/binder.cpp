// Binding points to a harmonic bake (binder.h): trilinear sampling of the flat sample table.
#include "cagebake/runtime/binder.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/huge_pages.h"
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

// One chunk's rows: counts, flags and points outside in small vectors; the entries in the
// arena of the thread that computed it (huge pages: a per-chunk vector of fresh 4 KiB pages
// cost the Ogre's bind ~8,000 page faults).
struct ChunkOut {
  std::vector<std::uint32_t> counts;
  const std::uint32_t* columns = nullptr;
  const double* values = nullptr;
  std::size_t entries = 0;
  std::vector<std::uint8_t> flags;
  std::vector<std::uint32_t> outside;
  std::size_t nearSurface = 0, missingCorners = 0, exactTests = 0, blendCapped = 0;
};

// A thread's working arrays, reused from chunk to chunk, and the arena its chunks' entries stay in.
struct BindScratch {
  std::vector<double> acc, vals, chunkValues;
  std::vector<std::uint32_t> scratch, cols, chunkColumns;
  std::vector<std::array<double, 4>> winding;
  InfluenceLimitWorkspace limit;
  detail::HugePageArena arena;
};

constexpr std::size_t kChunk = 256;

// The weights of one point (dense in w.acc), sparsified into w.cols / w.vals; returns how many
// entries. Records its flag, and the counts, in the chunk o.
std::size_t bindPoint(const HarmonicBakeFile& bake, const detail::CageSurfaceIndex& surface,
                      const HarmonicBindOptions& options, double cageDiagonal, std::size_t p, const Vec3& x,
                      BindScratch& w, ChunkOut& o) {
  const BakeSamples& s = bake.samples();
  const BakeGridLayout& L = s.layout;
  const std::size_t V = s.vertexCount;
  std::vector<double>& acc = w.acc;
  Cell cell;
  const bool onGrid = makeCell(L, x, cell);
  bool exact = false;
  const bool inside = classifyInside(bake, onGrid, cell, x, exact, w.winding);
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
        const float* row = s.weights(s.nearestInsideRow(indexPosition(L, x)));
        for (std::size_t i = 0; i < V; ++i) acc[i] = double(row[i]);
      }
    }
  } else {
    o.outside.push_back(std::uint32_t(p));
    flag = kPointExtended;
    if (options.outside == OutsidePolicy::Nearest) {
      const float* row = s.weights(s.nearestInsideRow(indexPosition(L, x)));
      for (std::size_t i = 0; i < V; ++i) acc[i] = double(row[i]);
    } else {
      haveRow = false;  // Defer: the caller fills it; Error: reported by the caller
    }
  }
  // --max-influences with the fit (influence_limit.h): the thresholded row, then its K weights.
  const bool fit = options.maxInfluences > 0 &&
                   resolveInfluenceChoice(options.influenceChoice, V, options.maxInfluences) == InfluenceChoice::Fit;
  std::size_t n = 0;
  if (haveRow) {
    n = sparsify(acc.data(), V, options.threshold, fit ? 0 : options.maxInfluences, w.scratch.data(), w.cols.data(), w.vals.data());
    if (fit)
      n = limitRowInfluences(bake.metadata().cageVertices, cageDiagonal, x, w.cols.data(), w.vals.data(), n,
                             options.maxInfluences, InfluenceChoice::Fit, w.cols.data(), w.vals.data(), w.limit);
  }
  o.counts.push_back(std::uint32_t(n));
  o.flags.push_back(flag);
  return n;
}

// The chunks' rows in point order: offsets by a prefix sum over the chunks, then every chunk's
// entries copied to their place in parallel (the same bytes for any thread count).
void assembleRows(const std::vector<ChunkOut>& out, std::size_t P, HarmonicBinding& b) {
  std::vector<std::uint64_t> firstEntry(out.size() + 1, 0);
  for (std::size_t c = 0; c < out.size(); ++c) firstEntry[c + 1] = firstEntry[c] + out[c].entries;
  const std::size_t nnz = std::size_t(firstEntry.back());
  b.weights.offsets.assign(P + 1, 0);
  detail::assignOnHugePages(b.weights.columns, nnz, std::uint32_t(0));
  detail::assignOnHugePages(b.weights.values, nnz, 0.0);
  b.flags.resize(P);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, out.size(), 4), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      const ChunkOut& o = out[c];
      const std::size_t first = std::size_t(firstEntry[c]);
      std::copy_n(o.columns, o.entries, b.weights.columns.begin() + std::ptrdiff_t(first));
      std::copy_n(o.values, o.entries, b.weights.values.begin() + std::ptrdiff_t(first));
      std::uint64_t at = firstEntry[c];
      for (std::size_t k = 0; k < o.counts.size(); ++k) {
        at += o.counts[k];
        b.weights.offsets[c * kChunk + k + 1] = at;
      }
      std::copy(o.flags.begin(), o.flags.end(), b.flags.begin() + std::ptrdiff_t(c * kChunk));
    }
  });
}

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
  const std::size_t V = s.vertexCount, P = points.size();
  if (options.maxInfluences < 0) throw std::invalid_argument("maxInfluences must be >= 0");
  if (!(options.threshold >= 0.0 && options.threshold < 1.0)) throw std::invalid_argument("threshold must be in [0, 1)");
  for (std::size_t p = 0; p < P; ++p)
    if (!isFinite(points[p]))
      throw Error(ExitCode::DataError, options.pointsName, "model point " + std::to_string(p) + " is not finite");
  const std::size_t width = options.maxInfluences > 0 ? std::min<std::size_t>(V, std::size_t(options.maxInfluences)) : V;

  const detail::CageSurfaceIndex surface(s.layout, bake.metadata().cageVertices, bake.metadata().cageTriangles);
  // --max-influences with the fit (influence_limit.h): the thresholded row, then its K weights.
  const double cageDiagonal = referencedBounds(bake.metadata().cageVertices, bake.metadata().cageTriangles).diagonal();
  const std::size_t chunks = (P + kChunk - 1) / kChunk;
  std::vector<ChunkOut> out(chunks);
  tbb::enumerable_thread_specific<BindScratch> scratches;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
    BindScratch& w = scratches.local();
    w.acc.resize(V);
    w.vals.resize(V);
    w.scratch.resize(V);
    w.cols.resize(V);
    for (std::size_t chunk = r.begin(); chunk != r.end(); ++chunk) {
      const std::size_t begin = chunk * kChunk, end = std::min(P, begin + kChunk);
      w.chunkColumns.resize((end - begin) * width);
      w.chunkValues.resize((end - begin) * width);
      ChunkOut& o = out[chunk];
      o.counts.reserve(end - begin);
      o.flags.reserve(end - begin);
      for (std::size_t p = begin; p < end; ++p) {
        const std::size_t n = bindPoint(bake, surface, options, cageDiagonal, p, points[p], w, o);
        std::copy_n(w.cols.begin(), n, w.chunkColumns.begin() + std::ptrdiff_t(o.entries));
        std::copy_n(w.vals.begin(), n, w.chunkValues.begin() + std::ptrdiff_t(o.entries));
        o.entries += n;
      }
      // The chunk's entries, exactly sized, into this thread's arena (kept until assembled).
      std::uint32_t* columns = w.arena.allocateArray<std::uint32_t>(o.entries);
      std::copy_n(w.chunkColumns.begin(), o.entries, columns);
      double* values = w.arena.allocateArray<double>(o.entries);
      std::copy_n(w.chunkValues.begin(), o.entries, values);
      o.columns = columns;
      o.values = values;
      if (options.progress) options.progress->fetch_add(end - begin, std::memory_order_relaxed);
    }
  });

  HarmonicBinding b;
  HarmonicBindReport rep;
  rep.points = P;
  assembleRows(out, P, b);
  for (const ChunkOut& o : out) {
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
                "fix the cage or bind with the outside policy nearest or mvc", {"outside"});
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
