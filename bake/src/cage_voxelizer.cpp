// Exact axis-line rasterisation of the cage, sample classification and cuts (cage_voxelizer.h).
#include "cagebake/bake/cage_voxelizer.h"

#include "cagebake/bake/surface_cells.h"
#include "sparse_voxelizer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace cagebake {
namespace {

using Int128 = __int128;

// 2^-24 voxel: a 4096-voxel grid spans 2^36 lattice units, so edge functions (products of two
// differences) stay below 2^74, far inside 128 bits.
constexpr int kFixedBits = 24;
constexpr double kFixedScale = double(std::int64_t(1) << kFixedBits);

struct LatticePoint {
  std::int64_t u, v;  // the two coordinates across the rasterisation axis
};

// Twice the signed area of (a, b, p): > 0 when p is left of a -> b.
inline Int128 edgeFunction(const LatticePoint& a, const LatticePoint& b, std::int64_t pu, std::int64_t pv) {
  return Int128(b.u - a.u) * Int128(pv - a.v) - Int128(b.v - a.v) * Int128(pu - a.u);
}

// Sign of the edge function at the perturbed line p + (du_p, dv_p): the tie rule shared by
// every triangle, so a line through a shared edge or vertex is claimed by exactly one side.
// uDominant: the perturbation along u is infinitely larger than along v (it is for the x and z
// lines, where u is the lower axis of the global order e_x >> e_y >> e_z; for y lines u = z).
// E changes by -(b.v - a.v) du_p + (b.u - a.u) dv_p.
inline int perturbedSign(Int128 e, const LatticePoint& a, const LatticePoint& b, bool uDominant) {
  if (e > 0) return 1;
  if (e < 0) return -1;
  const std::int64_t du = b.u - a.u, dv = b.v - a.v;
  if (uDominant) {
    if (dv != 0) return dv > 0 ? -1 : 1;
    return (du > 0) - (du < 0);
  }
  if (du != 0) return du > 0 ? 1 : -1;
  return (dv < 0) - (dv > 0);
}

inline std::int64_t floorDiv(std::int64_t x) { return x >= 0 ? x >> kFixedBits : -((-x + (1 << kFixedBits) - 1) >> kFixedBits); }
inline std::int64_t ceilDiv(std::int64_t x) { return -floorDiv(-x); }

struct LineCrossing {
  std::int64_t line;
  AxisCrossing crossing;
};

// Calls emit(line, crossing) for every grid line along axis a crossing triangle t.
template <class Emit>
void rasterizeTriangle(const Cage& cage, const std::vector<LatticePoint>& lattice, const std::vector<std::int64_t>& along,
                       const BakeDomain& d, int a, std::size_t t, Emit&& emit) {
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  const bool uDominant = b < c;
  const auto& tri = cage.triangles[t];
  const LatticePoint& p0 = lattice[tri[0]];
  const LatticePoint& p1 = lattice[tri[1]];
  const LatticePoint& p2 = lattice[tri[2]];
  const Int128 area = edgeFunction(p0, p1, p2.u, p2.v);
  if (area == 0) return;  // seen edge-on: no line crosses it (its neighbours take the lines)
  const std::int64_t j0 = std::max<std::int64_t>(0, ceilDiv(std::min({p0.u, p1.u, p2.u})));
  const std::int64_t j1 = std::min<std::int64_t>(d.dims[b] - 1, floorDiv(std::max({p0.u, p1.u, p2.u})));
  const std::int64_t k0 = std::max<std::int64_t>(0, ceilDiv(std::min({p0.v, p1.v, p2.v})));
  const std::int64_t k1 = std::min<std::int64_t>(d.dims[c] - 1, floorDiv(std::max({p0.v, p1.v, p2.v})));
  const double invArea = 1.0 / double(area);
  const Int128 sign = area > 0 ? 1 : -1;
  // Position along a = sum e_i X_i / (area 2^24), exactly: numerator < 2^113, denominator < 2^100.
  const Int128 denominator = sign * area * (Int128(1) << kFixedBits);
  for (std::int64_t k = k0; k <= k1; ++k) {
    const std::int64_t pv = k << kFixedBits;
    for (std::int64_t j = j0; j <= j1; ++j) {
      const std::int64_t pu = j << kFixedBits;
      const Int128 e0 = edgeFunction(p1, p2, pu, pv);
      const Int128 e1 = edgeFunction(p2, p0, pu, pv);
      const Int128 e2 = edgeFunction(p0, p1, pu, pv);
      const int s0 = perturbedSign(e0, p1, p2, uDominant);
      if (s0 == 0 || perturbedSign(e1, p2, p0, uDominant) != s0 || perturbedSign(e2, p0, p1, uDominant) != s0) continue;
      AxisCrossing x;
      x.triangle = std::int32_t(t);
      x.sign = s0;  // = sign of the projected area = sign of the normal's a component
      x.bary = {double(e0) * invArea, double(e1) * invArea, double(e2) * invArea};
      const Int128 numerator = sign * (e0 * along[tri[0]] + e1 * along[tri[1]] + e2 * along[tri[2]]);  // >= 0
      x.floorPosition = std::int64_t(numerator / denominator);
      x.onSample = numerator % denominator == 0;
      x.position = double(static_cast<long double>(numerator) / static_cast<long double>(denominator));
      emit(j + std::int64_t(d.dims[b]) * k, x);
    }
  }
}

AxisCrossings rasterizeAxis(const Cage& cage, const std::vector<std::array<std::int64_t, 3>>& snapped, const BakeDomain& d,
                            int a) {
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  std::vector<LatticePoint> lattice(snapped.size());
  std::vector<std::int64_t> along(snapped.size());
  for (std::size_t v = 0; v < snapped.size(); ++v) {
    lattice[v] = {snapped[v][std::size_t(b)], snapped[v][std::size_t(c)]};
    along[v] = snapped[v][std::size_t(a)];
  }

  const std::size_t nt = cage.triangleCount();
  std::vector<std::int64_t> offset(nt + 1, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nt, 64), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t t = r.begin(); t != r.end(); ++t) {
      std::int64_t n = 0;
      rasterizeTriangle(cage, lattice, along, d, a, t, [&](std::int64_t, const AxisCrossing&) { ++n; });
      offset[t + 1] = n;
    }
  });
  std::partial_sum(offset.begin(), offset.end(), offset.begin());
  std::vector<LineCrossing> raw(static_cast<std::size_t>(offset[nt]));
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nt, 64), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t t = r.begin(); t != r.end(); ++t) {
      std::int64_t at = offset[t];
      rasterizeTriangle(cage, lattice, along, d, a, t,
                        [&](std::int64_t line, const AxisCrossing& x) { raw[std::size_t(at++)] = {line, x}; });
    }
  });

  // Counting sort by line (stable: triangle order), then each line by exact cell (crossings at a
  // sample before those past it), rounded position, triangle.
  AxisCrossings out;
  out.axis = a;
  const std::int64_t lines = std::int64_t(d.dims[b]) * d.dims[c];
  out.lineStart.assign(std::size_t(lines) + 1, 0);
  for (const LineCrossing& x : raw) ++out.lineStart[std::size_t(x.line) + 1];
  std::partial_sum(out.lineStart.begin(), out.lineStart.end(), out.lineStart.begin());
  out.crossings.resize(raw.size());
  {
    std::vector<std::int64_t> fill(out.lineStart.begin(), out.lineStart.end() - 1);
    for (const LineCrossing& x : raw) out.crossings[std::size_t(fill[std::size_t(x.line)]++)] = x.crossing;
  }
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, lines, 256), [&](const tbb::blocked_range<std::int64_t>& r) {
    for (std::int64_t l = r.begin(); l != r.end(); ++l)
      std::sort(out.crossings.begin() + out.lineStart[std::size_t(l)], out.crossings.begin() + out.lineStart[std::size_t(l) + 1],
                [](const AxisCrossing& p, const AxisCrossing& q) {
                  if (p.floorPosition != q.floorPosition) return p.floorPosition < q.floorPosition;
                  if (p.onSample != q.onSample) return p.onSample;
                  if (p.position != q.position) return p.position < q.position;
                  return p.triangle < q.triangle;
                });
  });
  return out;
}

// Flat sample index of position i on line `line` of axis a, and the stride along a.
struct LineGeometry {
  std::int64_t base, stride;
  std::int32_t length;
};

LineGeometry lineGeometry(const BakeDomain& d, int a, std::int64_t line) {
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  std::int64_t coords[3] = {0, 0, 0};
  coords[b] = line % d.dims[b];
  coords[c] = line / d.dims[b];
  const std::int64_t strides[3] = {1, d.dims[0], std::int64_t(d.dims[0]) * d.dims[1]};
  return {coords[0] + strides[1] * coords[1] + strides[2] * coords[2], strides[a], d.dims[a]};
}

// Calls f(i, lo, hi) for the segments (i, i + 1) of a line, with [lo, hi) its crossings in the
// closed interval [i, i + 1]: every segment, or (withCrossingsOnly) only those with a crossing
// (a crossing at floor f lies on segment f, and also on f - 1 when it is exactly at sample f).
// Both visit segments in increasing i with the same windows, so they agree where both call f.
template <class F>
void forEachSegment(const AxisCrossings& ax, std::int64_t line, std::int32_t length, bool withCrossingsOnly, F&& f) {
  const std::int64_t begin = ax.lineStart[std::size_t(line)], end = ax.lineStart[std::size_t(line) + 1];
  std::int64_t lo = begin, hi = begin;
  const auto visit = [&](std::int32_t i) {
    while (lo < end && !ax.crossings[std::size_t(lo)].atOrAfter(i)) ++lo;
    if (hi < lo) hi = lo;
    while (hi < end && ax.crossings[std::size_t(hi)].atOrBefore(i + 1)) ++hi;
    f(i, lo, hi);
  };
  if (!withCrossingsOnly) {
    for (std::int32_t i = 0; i + 1 < length; ++i) visit(i);
    return;
  }
  std::int64_t last = -1;
  for (std::int64_t c = begin; c < end; ++c) {
    const AxisCrossing& x = ax.crossings[std::size_t(c)];
    for (std::int64_t i = x.onSample ? x.floorPosition - 1 : x.floorPosition; i <= x.floorPosition; ++i)
      if (i > last && i >= 0 && i + 1 < length) {
        visit(std::int32_t(i));
        last = i;
      }
  }
}

// Calls emit(cut) for every cut of the line; returns the number of repaired segments.
// inside(i): whether sample i of the line is Unknown; rowBase: the boundary row of crossing 0.
template <class Inside, class Emit>
std::int64_t cutsOfLine(const AxisCrossings& ax, const LineGeometry& g, int a, std::int64_t line, std::int64_t rowBase,
                        bool withCrossingsOnly, Inside&& inside, Emit&& emit) {
  const std::int64_t begin = ax.lineStart[std::size_t(line)], end = ax.lineStart[std::size_t(line) + 1];
  const std::int32_t plus = 2 * a + 1, minus = 2 * a;
  std::int64_t repaired = 0;
  forEachSegment(ax, line, g.length, withCrossingsOnly, [&](std::int32_t i, std::int64_t lo, std::int64_t hi) {
    const bool inA = inside(i), inB = inside(i + 1);
    if (!inA && !inB) return;
    const std::int64_t sA = g.base + g.stride * i, sB = sA + g.stride;
    if (lo < hi) {
      const double tA = std::clamp(ax.crossings[std::size_t(lo)].position - i, 0.0, 1.0);
      const double tB = std::clamp((i + 1) - ax.crossings[std::size_t(hi - 1)].position, 0.0, 1.0);
      if (inA) emit(harmonic::Cut{sA, plus, tA, std::int32_t(rowBase + lo)});
      if (inB) emit(harmonic::Cut{sB, minus, tB, std::int32_t(rowBase + hi - 1)});
    } else if (inA != inB) {
      // A rounding tie between axes: take the nearest crossing on the line.
      std::int64_t best = -1;
      double bestDistance = 0.0;
      if (lo > begin) { best = lo - 1; bestDistance = i - ax.crossings[std::size_t(lo - 1)].position; }
      if (hi < end) {
        const double dist = ax.crossings[std::size_t(hi)].position - (i + 1);
        if (best < 0 || dist < bestDistance) best = hi;
      }
      if (best < 0)
        throw std::logic_error("voxelizeCage: sample " + std::to_string(inA ? sA : sB) +
                               " is inside but its axis line " + std::to_string(a) + " never crosses the cage");
      const double t = ax.crossings[std::size_t(best)].position;
      const std::int32_t row = std::int32_t(rowBase + best);
      if (inA) emit(harmonic::Cut{sA, plus, std::clamp(t - i, 0.0, 1.0), row});
      else emit(harmonic::Cut{sB, minus, std::clamp((i + 1) - t, 0.0, 1.0), row});
      ++repaired;
    }
  });
  return repaired;
}

// Cuts of every line of every axis, count then fill (deterministic order); returns the repairs.
template <class InsideOf>
std::int64_t collectCuts(const BakeDomain& domain, const std::array<AxisCrossings, 3>& axes, bool withCrossingsOnly,
                         InsideOf&& insideOf, std::vector<harmonic::Cut>& cuts) {
  std::int64_t repairedTotal = 0, rowBase = 0;
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const AxisCrossings& ax = axes[std::size_t(a)];
    const std::int64_t lines = std::int64_t(domain.dims[b]) * domain.dims[c];
    std::vector<std::int64_t> start(std::size_t(lines) + 1, 0);
    std::vector<std::int64_t> repaired(std::size_t(lines), 0);
    const auto run = [&](std::int64_t l, auto&& emit) {
      const LineGeometry g = lineGeometry(domain, a, l);
      return cutsOfLine(ax, g, a, l, rowBase, withCrossingsOnly, [&](std::int32_t i) { return insideOf(g, i); }, emit);
    };
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, lines, 64), [&](const tbb::blocked_range<std::int64_t>& r) {
      for (std::int64_t l = r.begin(); l != r.end(); ++l) {
        std::int64_t n = 0;
        repaired[std::size_t(l)] = run(l, [&](const harmonic::Cut&) { ++n; });
        start[std::size_t(l) + 1] = n;
      }
    });
    std::partial_sum(start.begin(), start.end(), start.begin());
    const std::size_t first = cuts.size();
    cuts.resize(first + std::size_t(start[std::size_t(lines)]));
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, lines, 64), [&](const tbb::blocked_range<std::int64_t>& r) {
      for (std::int64_t l = r.begin(); l != r.end(); ++l) {
        std::size_t at = first + std::size_t(start[std::size_t(l)]);
        run(l, [&](const harmonic::Cut& cut) { cuts[at++] = cut; });
      }
    });
    repairedTotal += std::accumulate(repaired.begin(), repaired.end(), std::int64_t(0));
    rowBase += std::int64_t(ax.crossings.size());
  }
  return repairedTotal;
}

// The axis segments between two exterior samples with >= 2 crossings (wallCuts' rule).
template <class OutsideOf>
std::vector<harmonic::WallCut> collectWalls(const BakeDomain& domain, const std::array<AxisCrossings, 3>& axes,
                                            const Cage& cage, bool withCrossingsOnly, OutsideOf&& outsideOf) {
  std::vector<harmonic::WallCut> walls;
  const auto opposite = [&](const AxisCrossing& c1, const AxisCrossing& c2) {
    return dot(cage.normals[std::size_t(c1.triangle)], cage.normals[std::size_t(c2.triangle)]) < harmonic::kMaxOppositeWallCosine;
  };
  std::int64_t rowBase = 0;
  for (int a = 0; a < 3; ++a) {
    const AxisCrossings& ax = axes[std::size_t(a)];
    const std::int64_t lines = std::int64_t(ax.lineStart.size()) - 1;
    for (std::int64_t line = 0; line < lines; ++line) {
      if (ax.lineStart[std::size_t(line) + 1] - ax.lineStart[std::size_t(line)] < 2) continue;
      const LineGeometry g = lineGeometry(domain, a, line);
      forEachSegment(ax, line, g.length, withCrossingsOnly, [&](std::int32_t i, std::int64_t lo, std::int64_t hi) {
        if (hi - lo < 2) return;
        if (!outsideOf(g, i) || !outsideOf(g, i + 1)) return;
        const std::int64_t sA = g.base + g.stride * i, sB = sA + g.stride;
        const auto& X = ax.crossings;
        walls.push_back({sA, X[std::size_t(lo)].position - i, X[std::size_t(lo) + 1].position - i, std::int32_t(rowBase + lo),
                         std::int32_t(rowBase + lo + 1), opposite(X[std::size_t(lo)], X[std::size_t(lo) + 1])});
        walls.push_back({sB, (i + 1) - X[std::size_t(hi) - 1].position, (i + 1) - X[std::size_t(hi) - 2].position,
                         std::int32_t(rowBase + hi - 1), std::int32_t(rowBase + hi - 2),
                         opposite(X[std::size_t(hi) - 1], X[std::size_t(hi) - 2])});
      });
    }
    rowBase += std::int64_t(ax.crossings.size());
  }
  return walls;
}

}  // namespace

std::vector<harmonic::WallCut> wallCuts(const CageVoxelization& vox, const Cage& cage) {
  const auto& classes = vox.system.classes;
  return collectWalls(vox.domain, vox.axes, cage, false, [&](const LineGeometry& g, std::int32_t i) {
    return classes[std::size_t(g.base + g.stride * i)] == harmonic::SampleClass::Outside;
  });
}

std::int64_t CageVoxelization::rowOf(int a, std::int64_t c) const {
  std::int64_t offset = 0;
  for (int k = 0; k < a; ++k) offset += std::int64_t(axes[std::size_t(k)].crossings.size());
  return offset + c;
}

std::size_t estimateVoxelizationBytes(const Cage& cage, const BakeDomain& domain) {
  double projected = 0.0;  // sum over axes of the projected area in voxels^2 = expected crossings
  for (std::size_t t = 0; t < cage.triangleCount(); ++t)
    projected += cage.areas[t] * (std::fabs(cage.normals[t].x) + std::fabs(cage.normals[t].y) + std::fabs(cage.normals[t].z));
  projected /= domain.voxelSize * domain.voxelSize;
  // classes (1 byte per sample); per crossing: the unsorted copy and the sorted one (56 + 48),
  // its boundary-value row (3 x 12 + 8) and up to two cuts (2 x 24).
  const double perCrossing = 56 + 48 + 44 + 48;
  return std::size_t(domain.sampleCount()) + std::size_t(projected * 1.1 * perCrossing + 3 * 8.0 * domain.dims[0] * domain.dims[1]);
}

namespace {

std::array<AxisCrossings, 3> rasterizeCage(const Cage& cage, const BakeDomain& domain) {
  std::vector<std::array<std::int64_t, 3>> snapped(cage.vertexCount());
  for (std::size_t v = 0; v < snapped.size(); ++v) {
    const Vec3 q = domain.toIndex(cage.vertices[v]);
    snapped[v] = {std::llround(q.x * kFixedScale), std::llround(q.y * kFixedScale), std::llround(q.z * kFixedScale)};
  }
  std::array<AxisCrossings, 3> axes;
  for (int a = 0; a < 3; ++a) axes[std::size_t(a)] = rasterizeAxis(cage, snapped, domain, a);
  return axes;
}

// One row per crossing (axis 0 first), the 3 hat-function values of its triangle.
harmonic::BoundaryValues boundaryValuesOf(const Cage& cage, const std::array<AxisCrossings, 3>& axes) {
  std::int64_t rows = 0;
  for (const auto& ax : axes) rows += std::int64_t(ax.crossings.size());
  harmonic::BoundaryValues bv;
  bv.columns = std::int32_t(cage.vertexCount());
  bv.rowStart.resize(std::size_t(rows) + 1);
  bv.column.resize(std::size_t(rows) * 3);
  bv.value.resize(std::size_t(rows) * 3);
  for (std::int64_t r = 0; r <= rows; ++r) bv.rowStart[std::size_t(r)] = 3 * r;
  std::int64_t base = 0;
  for (int a = 0; a < 3; ++a) {
    const auto& cr = axes[std::size_t(a)].crossings;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cr.size(), 4096), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t c = r.begin(); c != r.end(); ++c) {
        const auto& tri = cage.triangles[std::size_t(cr[c].triangle)];
        for (int k = 0; k < 3; ++k) {
          bv.column[std::size_t(3 * (base + std::int64_t(c)) + k)] = std::int32_t(tri[std::size_t(k)]);
          bv.value[std::size_t(3 * (base + std::int64_t(c)) + k)] = cr[c].bary[std::size_t(k)];
        }
      }
    });
    base += std::int64_t(cr.size());
  }
  return bv;
}

}  // namespace

CageVoxelization voxelizeCage(const Cage& cage, const BakeDomain& domain, double tinyTheta) {
  CageVoxelization vox;
  vox.domain = domain;
  vox.axes = rasterizeCage(cage, domain);

  // Classification along the x lines.
  auto& sys = vox.system;
  sys.nx = domain.dims[0];
  sys.ny = domain.dims[1];
  sys.nz = domain.dims[2];
  sys.tinyTheta = tinyTheta;
  sys.classes.assign(std::size_t(domain.sampleCount()), harmonic::SampleClass::Outside);
  const AxisCrossings& xs = vox.axes[0];
  const std::int64_t xLines = std::int64_t(domain.dims[1]) * domain.dims[2];
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, xLines, 64), [&](const tbb::blocked_range<std::int64_t>& r) {
    for (std::int64_t line = r.begin(); line != r.end(); ++line) {
      const LineGeometry g = lineGeometry(domain, 0, line);
      std::int64_t c = xs.lineStart[std::size_t(line)];
      const std::int64_t end = xs.lineStart[std::size_t(line) + 1];
      int winding = 0;
      for (std::int32_t i = 0; i < g.length && (c < end || winding != 0); ++i) {
        for (; c < end && xs.crossings[std::size_t(c)].atOrBefore(i); ++c) winding -= xs.crossings[std::size_t(c)].sign;
        if (winding > 0) sys.classes[std::size_t(g.base + i)] = harmonic::SampleClass::Unknown;
      }
    }
  });
  vox.insideSamples = std::count(sys.classes.begin(), sys.classes.end(), harmonic::SampleClass::Unknown);

  vox.boundaryValues = boundaryValuesOf(cage, vox.axes);

  // Cuts, line by line: count, then fill at fixed offsets (deterministic order).
  vox.repairedSegments = collectCuts(domain, vox.axes, false, [&](const LineGeometry& g, std::int32_t i) {
    return sys.classes[std::size_t(g.base + g.stride * i)] == harmonic::SampleClass::Unknown;
  }, sys.cuts);
  return vox;
}

// ---- The sparse voxelisation (sparse_voxelizer.h) ----
namespace {

using harmonic::BlockClasses;
using harmonic::SampleClass;
constexpr int kB = harmonic::kClassBlockSide;

// 1 per block that some triangle comes within `reach` samples of (its block box, widened by
// reach and a hair, touches the triangle).
std::vector<std::uint8_t> surfaceBlockMask(const Cage& cage, const BakeDomain& d, const BlockClasses& bc, int reach) {
  std::vector<std::vector<std::int64_t>> hits(cage.triangleCount());
  const double half = 0.5 * (kB - 1) + reach + 1e-6;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cage.triangleCount(), 16), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t t = r.begin(); t != r.end(); ++t) {
      const auto& tri = cage.triangles[t];
      const Vec3 p[3] = {d.toIndex(cage.vertices[tri[0]]), d.toIndex(cage.vertices[tri[1]]), d.toIndex(cage.vertices[tri[2]])};
      std::int64_t lo[3], hi[3];
      for (int a = 0; a < 3; ++a) {
        const double mn = std::min({p[0][a], p[1][a], p[2][a]}) - reach - 1.0, mx = std::max({p[0][a], p[1][a], p[2][a]}) + reach + 1.0;
        lo[a] = std::clamp<std::int64_t>(std::int64_t(std::floor(mn / kB)), 0, bc.blocks[std::size_t(a)] - 1);
        hi[a] = std::clamp<std::int64_t>(std::int64_t(std::floor(mx / kB)), 0, bc.blocks[std::size_t(a)] - 1);
      }
      for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
        for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
          for (std::int64_t x = lo[0]; x <= hi[0]; ++x) {
            const Vec3 centre(kB * double(x) + 0.5 * (kB - 1), kB * double(y) + 0.5 * (kB - 1), kB * double(z) + 0.5 * (kB - 1));
            if (triangleTouchesBox(p[0] - centre, p[1] - centre, p[2] - centre, half)) hits[t].push_back(bc.blockIndex(x, y, z));
          }
    }
  });
  std::vector<std::uint8_t> mask(std::size_t(bc.blockCount()), 0);
  for (const auto& h : hits)
    for (std::int64_t b : h) mask[std::size_t(b)] = 1;
  return mask;
}

// x-line winding classes, visited at increasing i (voxelizeCage's rule: inside when the winding
// of the crossings at or before i is > 0).
struct WindingWalk {
  const AxisCrossings& xs;
  std::int64_t c, end;
  int winding = 0;
  WindingWalk(const AxisCrossings& x, std::int64_t line) : xs(x), c(x.lineStart[std::size_t(line)]), end(x.lineStart[std::size_t(line) + 1]) {}
  SampleClass at(std::int32_t i) {
    for (; c < end && xs.crossings[std::size_t(c)].atOrBefore(i); ++c) winding -= xs.crossings[std::size_t(c)].sign;
    return winding > 0 ? SampleClass::Unknown : SampleClass::Outside;
  }
};

BlockClasses classifyBlocks(const Cage& cage, const BakeDomain& d, const AxisCrossings& xs, int reach) {
  BlockClasses bc;
  bc.dims = d.dims;
  for (int a = 0; a < 3; ++a) bc.blocks[std::size_t(a)] = (d.dims[std::size_t(a)] + kB - 1) / kB;
  const std::vector<std::uint8_t> surface = surfaceBlockMask(cage, d, bc, reach);
  bc.table.assign(surface.size(), 0);
  std::int32_t stored = 0;
  for (std::size_t b = 0; b < surface.size(); ++b) bc.table[b] = surface[b] ? stored++ : -1;
  bc.stored.assign(std::size_t(stored) * harmonic::kClassBlockVolume, SampleClass::Outside);
  const std::int64_t rows = std::int64_t(bc.blocks[1]) * bc.blocks[2];
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, rows, 4), [&](const tbb::blocked_range<std::int64_t>& r) {
    for (std::int64_t row = r.begin(); row != r.end(); ++row) {
      const std::int64_t by = row % bc.blocks[1], bz = row / bc.blocks[1];
      const std::int64_t first = bc.blockIndex(0, by, bz);
      // Other blocks: the class of their first sample.
      WindingWalk w(xs, kB * by + d.dims[1] * kB * bz);
      bool anySurface = false;
      for (std::int64_t bx = 0; bx < bc.blocks[0]; ++bx) {
        std::int32_t& t = bc.table[std::size_t(first + bx)];
        const SampleClass c = w.at(std::int32_t(kB * bx));
        if (t < 0) t = -1 - std::int32_t(c);
        else anySurface = true;
      }
      if (!anySurface) continue;
      for (std::int64_t k = kB * bz; k < std::min<std::int64_t>(kB * (bz + 1), d.dims[2]); ++k)
        for (std::int64_t j = kB * by; j < std::min<std::int64_t>(kB * (by + 1), d.dims[1]); ++j) {
          WindingWalk line(xs, j + d.dims[1] * k);
          const std::size_t local = std::size_t(kB * ((j - kB * by) + kB * (k - kB * bz)));
          for (std::int64_t bx = 0; bx < bc.blocks[0]; ++bx) {
            const std::int32_t t = bc.table[std::size_t(first + bx)];
            if (t < 0) continue;
            SampleClass* out = bc.stored.data() + std::size_t(t) * harmonic::kClassBlockVolume + local;
            for (std::int64_t i = kB * bx; i < std::min<std::int64_t>(kB * (bx + 1), d.dims[0]); ++i) out[i - kB * bx] = line.at(std::int32_t(i));
          }
        }
    }
  });
  return bc;
}

// Class of sample i of a line through the block table.
SampleClass classOnLine(const BlockClasses& bc, const BakeDomain& d, const LineGeometry& g, std::int32_t i) {
  const std::int64_t s = g.base + g.stride * i;
  return bc.at(s % d.dims[0], (s / d.dims[0]) % d.dims[1], s / (std::int64_t(d.dims[0]) * d.dims[1]));
}

}  // namespace

std::int64_t SparseCageVoxelization::rowOf(int a, std::int64_t c) const {
  std::int64_t offset = 0;
  for (int k = 0; k < a; ++k) offset += std::int64_t(axes[std::size_t(k)].crossings.size());
  return offset + c;
}

harmonic::SystemInputView SparseCageVoxelization::input() const {
  harmonic::SystemInputView v;
  v.dims = domain.dims;
  v.classes.dims = domain.dims;
  v.classes.blocks = &classes;
  v.cuts = &cuts;
  v.dirichlet = &dirichlet;
  v.tinyTheta = tinyTheta;
  return v;
}

std::size_t estimateSparseVoxelizationBytes(const Cage& cage, const BakeDomain& domain, int reach) {
  double area = 0.0, projected = 0.0;
  for (std::size_t t = 0; t < cage.triangleCount(); ++t) {
    area += cage.areas[t];
    projected += cage.areas[t] * (std::fabs(cage.normals[t].x) + std::fabs(cage.normals[t].y) + std::fabs(cage.normals[t].z));
  }
  const double h2 = domain.voxelSize * domain.voxelSize;
  // Surface blocks: the surface's area in blocks times the slab it sweeps (8 + 2 reach thick),
  // twice for blocks the surface cuts obliquely; 512 bytes each.
  const double side = double(harmonic::kClassBlockSide);
  const double surfaceBlocks = 2.0 * (area / h2) / (side * side) * ((side + 2.0 * reach) / side) + 64.0;
  const double blocks = double(domain.sampleCount()) / (side * side * side);
  const double perCrossing = 56 + 48 + 44 + 48;  // as estimateVoxelizationBytes
  return std::size_t(blocks * 4 + surfaceBlocks * (harmonic::kClassBlockVolume + 64) + projected / h2 * 1.1 * perCrossing +
                     3 * 16.0 * domain.dims[0] * domain.dims[1]);
}

SparseCageVoxelization voxelizeCageSparse(const Cage& cage, const BakeDomain& domain, double tinyTheta, int reach) {
  if (reach < 1) throw std::invalid_argument("voxelizeCageSparse: reach must be >= 1, got " + std::to_string(reach));
  SparseCageVoxelization vox;
  vox.domain = domain;
  vox.tinyTheta = tinyTheta;
  vox.reach = reach;
  vox.axes = rasterizeCage(cage, domain);
  vox.classes = classifyBlocks(cage, domain, vox.axes[0], reach);
  vox.insideSamples = vox.classes.count(SampleClass::Unknown);
  vox.boundaryValues = boundaryValuesOf(cage, vox.axes);
  collectCuts(domain, vox.axes, true, [&](const LineGeometry& g, std::int32_t i) {
    return classOnLine(vox.classes, domain, g, i) == SampleClass::Unknown;
  }, vox.cuts);
  return vox;
}

std::vector<harmonic::WallCut> wallCuts(const SparseCageVoxelization& vox, const Cage& cage) {
  return collectWalls(vox.domain, vox.axes, cage, true, [&](const LineGeometry& g, std::int32_t i) {
    return classOnLine(vox.classes, vox.domain, g, i) == SampleClass::Outside;
  });
}

}  // namespace cagebake
