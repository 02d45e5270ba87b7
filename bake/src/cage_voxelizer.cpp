// Exact axis-line rasterisation of the cage, sample classification and cuts (cage_voxelizer.h).
#include "cagebake/bake/cage_voxelizer.h"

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

// Calls emit(cut) for every cut of the line; returns the number of repaired segments.
template <class Emit>
std::int64_t cutsOfLine(const CageVoxelization& vox, int a, std::int64_t line, Emit&& emit) {
  const AxisCrossings& ax = vox.axes[std::size_t(a)];
  const LineGeometry g = lineGeometry(vox.domain, a, line);
  const std::int64_t begin = ax.lineStart[std::size_t(line)], end = ax.lineStart[std::size_t(line) + 1];
  const auto& classes = vox.system.classes;
  const auto inside = [&](std::int32_t i) { return classes[std::size_t(g.base + g.stride * i)] == harmonic::SampleClass::Unknown; };
  const std::int32_t plus = 2 * a + 1, minus = 2 * a;
  std::int64_t repaired = 0, lo = begin, hi = begin;
  for (std::int32_t i = 0; i + 1 < g.length; ++i) {
    while (lo < end && !ax.crossings[std::size_t(lo)].atOrAfter(i)) ++lo;
    if (hi < lo) hi = lo;
    while (hi < end && ax.crossings[std::size_t(hi)].atOrBefore(i + 1)) ++hi;
    const bool inA = inside(i), inB = inside(i + 1);
    if (!inA && !inB) continue;
    const std::int64_t sA = g.base + g.stride * i, sB = sA + g.stride;
    if (lo < hi) {
      const double tA = std::clamp(ax.crossings[std::size_t(lo)].position - i, 0.0, 1.0);
      const double tB = std::clamp((i + 1) - ax.crossings[std::size_t(hi - 1)].position, 0.0, 1.0);
      if (inA) emit(harmonic::Cut{sA, plus, tA, std::int32_t(vox.rowOf(a, lo))});
      if (inB) emit(harmonic::Cut{sB, minus, tB, std::int32_t(vox.rowOf(a, hi - 1))});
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
      const std::int32_t row = std::int32_t(vox.rowOf(a, best));
      if (inA) emit(harmonic::Cut{sA, plus, std::clamp(t - i, 0.0, 1.0), row});
      else emit(harmonic::Cut{sB, minus, std::clamp((i + 1) - t, 0.0, 1.0), row});
      ++repaired;
    }
  }
  return repaired;
}

}  // namespace

std::vector<harmonic::WallCut> wallCuts(const CageVoxelization& vox, const Cage& cage) {
  std::vector<harmonic::WallCut> walls;
  const auto opposite = [&](const AxisCrossing& c1, const AxisCrossing& c2) {
    return dot(cage.normals[std::size_t(c1.triangle)], cage.normals[std::size_t(c2.triangle)]) < harmonic::kMaxOppositeWallCosine;
  };
  const auto& classes = vox.system.classes;
  for (int a = 0; a < 3; ++a) {
    const AxisCrossings& ax = vox.axes[std::size_t(a)];
    const std::int64_t lines = std::int64_t(ax.lineStart.size()) - 1;
    for (std::int64_t line = 0; line < lines; ++line) {
      const std::int64_t begin = ax.lineStart[std::size_t(line)], end = ax.lineStart[std::size_t(line) + 1];
      if (end - begin < 2) continue;
      const LineGeometry g = lineGeometry(vox.domain, a, line);
      std::int64_t lo = begin, hi = begin;
      for (std::int32_t i = 0; i + 1 < g.length; ++i) {
        while (lo < end && !ax.crossings[std::size_t(lo)].atOrAfter(i)) ++lo;
        if (hi < lo) hi = lo;
        while (hi < end && ax.crossings[std::size_t(hi)].atOrBefore(i + 1)) ++hi;
        if (hi - lo < 2) continue;
        const std::int64_t sA = g.base + g.stride * i, sB = sA + g.stride;
        if (classes[std::size_t(sA)] != harmonic::SampleClass::Outside || classes[std::size_t(sB)] != harmonic::SampleClass::Outside)
          continue;
        const auto& X = ax.crossings;
        walls.push_back({sA, X[std::size_t(lo)].position - i, X[std::size_t(lo) + 1].position - i, std::int32_t(vox.rowOf(a, lo)),
                         std::int32_t(vox.rowOf(a, lo + 1)), opposite(X[std::size_t(lo)], X[std::size_t(lo) + 1])});
        walls.push_back({sB, (i + 1) - X[std::size_t(hi) - 1].position, (i + 1) - X[std::size_t(hi) - 2].position,
                         std::int32_t(vox.rowOf(a, hi - 1)), std::int32_t(vox.rowOf(a, hi - 2)),
                         opposite(X[std::size_t(hi) - 1], X[std::size_t(hi) - 2])});
      }
    }
  }
  return walls;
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

CageVoxelization voxelizeCage(const Cage& cage, const BakeDomain& domain, double tinyTheta) {
  CageVoxelization vox;
  vox.domain = domain;
  std::vector<std::array<std::int64_t, 3>> snapped(cage.vertexCount());
  for (std::size_t v = 0; v < snapped.size(); ++v) {
    const Vec3 q = domain.toIndex(cage.vertices[v]);
    snapped[v] = {std::llround(q.x * kFixedScale), std::llround(q.y * kFixedScale), std::llround(q.z * kFixedScale)};
  }
  for (int a = 0; a < 3; ++a) vox.axes[std::size_t(a)] = rasterizeAxis(cage, snapped, domain, a);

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

  // Boundary values: one row per crossing.
  std::int64_t rows = 0;
  for (const auto& ax : vox.axes) rows += std::int64_t(ax.crossings.size());
  auto& bv = vox.boundaryValues;
  bv.columns = std::int32_t(cage.vertexCount());
  bv.rowStart.resize(std::size_t(rows) + 1);
  bv.column.resize(std::size_t(rows) * 3);
  bv.value.resize(std::size_t(rows) * 3);
  for (std::int64_t r = 0; r <= rows; ++r) bv.rowStart[std::size_t(r)] = 3 * r;
  for (int a = 0; a < 3; ++a) {
    const auto& cr = vox.axes[std::size_t(a)].crossings;
    const std::int64_t base = vox.rowOf(a, 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cr.size(), 4096), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t c = r.begin(); c != r.end(); ++c) {
        const auto& tri = cage.triangles[std::size_t(cr[c].triangle)];
        for (int k = 0; k < 3; ++k) {
          bv.column[std::size_t(3 * (base + std::int64_t(c)) + k)] = std::int32_t(tri[std::size_t(k)]);
          bv.value[std::size_t(3 * (base + std::int64_t(c)) + k)] = cr[c].bary[std::size_t(k)];
        }
      }
    });
  }

  // Cuts, line by line: count, then fill at fixed offsets (deterministic order).
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const std::int64_t lines = std::int64_t(domain.dims[b]) * domain.dims[c];
    std::vector<std::int64_t> start(std::size_t(lines) + 1, 0);
    std::vector<std::int64_t> repaired(std::size_t(lines), 0);
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, lines, 64), [&](const tbb::blocked_range<std::int64_t>& r) {
      for (std::int64_t l = r.begin(); l != r.end(); ++l) {
        std::int64_t n = 0;
        repaired[std::size_t(l)] = cutsOfLine(vox, a, l, [&](const harmonic::Cut&) { ++n; });
        start[std::size_t(l) + 1] = n;
      }
    });
    std::partial_sum(start.begin(), start.end(), start.begin());
    const std::size_t first = sys.cuts.size();
    sys.cuts.resize(first + std::size_t(start[std::size_t(lines)]));
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, lines, 64), [&](const tbb::blocked_range<std::int64_t>& r) {
      for (std::int64_t l = r.begin(); l != r.end(); ++l) {
        std::size_t at = first + std::size_t(start[std::size_t(l)]);
        cutsOfLine(vox, a, l, [&](const harmonic::Cut& cut) { sys.cuts[at++] = cut; });
      }
    });
    vox.repairedSegments += std::accumulate(repaired.begin(), repaired.end(), std::int64_t(0));
  }
  return vox;
}

}  // namespace cagebake
