// cagebake_bench_surface [--data DIR] [--bakes DIR] [--repeat N] [--points N] [CAGE.obj ...]
//
// Bound harmonic weights near the cage (docs/runtime.md "Near the surface"), on the four QMVC
// cages (or the cages given, e.g. tests/bench/surface_cages/*.obj) baked at 64 and 128 with the
// real CLI (kept in the bakes directory and reused). Per bake, at points on the cage faces
// (random faces, anywhere / within 1e-3 barycentric of an edge / of a vertex, moved inside by
// up to 1e-6 x diagonal), points within two voxels of the faces, edges and vertices, and random
// inside points:
//   max |w - hat| on the faces, for `bind` (threshold 0, every weight), the plain trilinear
//     weights (sampleBakeWeights over the valued corners, normalised: the rule before the blend)
//     and mean value coordinates (an independent interpolant that is exact on the cage too);
//   the same beyond the thin-part term (d / T) |h(q) - h(p)| (T: the cage's thickness along the
//     normal, q across it), which weights linear across a thin part, harmonic ones included,
//     have: the method's part of the error;
//   the face points over 1e-4, and of them those where mean value coordinates are over 5e-5;
//   min w, max |sum w - 1|, max |sum w v - x| / diagonal;
//   the largest change across the medial surfaces of convex edges (pairs 2e-9 x diagonal
//     apart, 0.05 to 2.5 voxels deep);
// then the bind time of each QMVC model from its bake (default options, best of N, 1 and 2
// threads) against the plain trilinear sampling of the same points. CAGEBAKE_BENCH_EXPLAIN=1
// prints where the largest face error and medial change are. Not registered with ctest.
#include <sys/stat.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "cagebake/bind/closed_form_bind.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/triangle_geometry.h"
#include "cagebake/runtime/binder.h"
#include "cagebake/runtime/harmonic_bake_file.h"
#include "runtime_surface_probes.h"  // tests/unit: the tests' probe generators

#ifndef CAGEBAKE_BENCH_DATA_DIR
#define CAGEBAKE_BENCH_DATA_DIR "."
#endif
#ifndef CAGEBAKE_BENCH_BAKE_DIR
#define CAGEBAKE_BENCH_BAKE_DIR "."
#endif
#ifndef CAGEBAKE_BIN
#define CAGEBAKE_BIN "cagebake"
#endif

namespace {

using namespace cagebake;

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string stem(const std::string& path) {
  std::string s = path.substr(path.find_last_of('/') + 1);
  return s.substr(0, s.find_last_of('.'));
}

double distanceToCage(const Cage& cage, const Vec3& x) {
  double best = HUGE_VAL;
  Vec3 bary;
  for (const Triangle& t : cage.triangles)
    best = std::min(best, norm(x - closestPointOnTriangle(x, cage.vertices[t[0]], cage.vertices[t[1]], cage.vertices[t[2]], bary)));
  return best;
}

// How far the ray p + t n (t > 0) goes before it meets the cage again (every triangle), and
// the hat values where it does (hit: the triangle and barycentric coordinates).
double thickness(const Cage& cage, const Vec3& p, const Vec3& n, std::uint32_t* hit = nullptr, Vec3* hitBary = nullptr) {
  double best = HUGE_VAL;
  for (std::size_t k = 0; k < cage.triangles.size(); ++k) {
    const Triangle& t = cage.triangles[k];
    const Vec3 a = cage.vertices[t[0]], e1 = cage.vertices[t[1]] - a, e2 = cage.vertices[t[2]] - a, pv = cross(n, e2);
    const double det = dot(e1, pv);
    if (det == 0.0) continue;
    const Vec3 tv = p - a, qv = cross(tv, e1);
    const double u = dot(tv, pv) / det, v = dot(n, qv) / det, tt = dot(e2, qv) / det;
    if (u >= 0 && v >= 0 && u + v <= 1 && tt > 1e-9 * norm(e1) && tt < best) {
      best = tt;
      if (hit) *hit = std::uint32_t(k), *hitBary = {1 - u - v, u, v};
    }
  }
  return best;
}

// The distance between x's closest point on the cage and p.
double closestShift(const Cage& cage, const Vec3& x, const Vec3& p) {
  double best = HUGE_VAL;
  Vec3 q, bary;
  for (const Triangle& t : cage.triangles) {
    const Vec3 c = closestPointOnTriangle(x, cage.vertices[t[0]], cage.vertices[t[1]], cage.vertices[t[2]], bary);
    if (norm(x - c) < best) best = norm(x - c), q = c;
  }
  return norm(q - p);
}

struct Probe {
  Vec3 x;
  int kind;             // 0 on a face, 1 within two voxels, 2 random inside
  std::uint32_t triangle;
  Vec3 bary;            // kind 0: the hat weights on the triangle
};

// Points as described above; every one inside (winding number > 1/2).
std::vector<Probe> probes(const Cage& cage, double voxel, std::size_t count, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::array<double, 4>> scratch;
  std::vector<Probe> out;
  const auto inside = [&](const Vec3& x) { return windingNumber(cage.vertices, cage.triangles, x, scratch) > 0.5; };
  for (int kind = 0; kind < 2; ++kind)
    for (int mode = 0; mode < 3; ++mode)
      for (std::size_t n = 0; n < count; ++n) {
        const testing::OnFace f = testing::randomFacePoint(cage, mode, rng, u);
        const double depth = kind == 0 ? 1e-6 * cage.diagonal * std::max(1e-3, u(rng)) : 2.0 * voxel * u(rng);
        const Vec3 x = f.point + depth * testing::inwardNormal(cage, f.triangle);
        if (inside(x) && distanceToCage(cage, x) > 1e-9 * cage.diagonal) out.push_back({x, kind, f.triangle, f.bary});
      }
  const Vec3 lo = cage.boundsMin, hi = cage.boundsMax;
  for (std::size_t n = 0, tries = 0; n < 2 * count && tries < 200 * count; ++tries) {
    const Vec3 x{lo.x + (hi.x - lo.x) * u(rng), lo.y + (hi.y - lo.y) * u(rng), lo.z + (hi.z - lo.z) * u(rng)};
    if (inside(x)) out.push_back({x, 2, 0, {}}), ++n;
  }
  return out;
}

struct Figures {
  double hat = 0.0, minW = 0.0, unity = 0.0, linear = 0.0;
  double pointHat = 0.0;  // of the last face point
  double beyondThin = 0.0;  // max |w - hat| less the thin-part term (d / T) |h(q) - h(p)|, componentwise
};

// A face point x = p + d n whose cage is T thick along n (to q on the far wall): any weights
// linear across the part (harmonic coordinates in a slab much thinner than it is wide, to leading
// order; the blend's rule there) differ from h(p) by (d / T) |h(q) - h(p)|. What is left beyond
// that term is the method's.
void accumulateBeyondThin(Figures& f, const Cage& cage, const Probe& p, const double* w) {
  const Triangle& t = cage.triangles[p.triangle];
  const Vec3 n = -1.0 * triangleNormal(cage.vertices[t[0]], cage.vertices[t[1]], cage.vertices[t[2]]);
  const Vec3 p0 = p.bary[0] * cage.vertices[t[0]] + p.bary[1] * cage.vertices[t[1]] + p.bary[2] * cage.vertices[t[2]];
  std::uint32_t far = 0;
  Vec3 farBary;
  const double T = thickness(cage, p0, n, &far, &farBary), d = norm(p.x - p0);
  std::vector<double> hp(cage.vertexCount(), 0.0), hq(cage.vertexCount(), 0.0);
  for (int k = 0; k < 3; ++k) hp[t[std::size_t(k)]] += p.bary[k];
  if (std::isfinite(T))
    for (int k = 0; k < 3; ++k) hq[cage.triangles[far][std::size_t(k)]] += farBary[k];
  for (std::size_t i = 0; i < hp.size(); ++i) {
    const double thin = std::isfinite(T) ? (d / T) * std::fabs(hq[i] - hp[i]) : 0.0;
    f.beyondThin = std::max(f.beyondThin, std::fabs(w[i] - hp[i]) - thin);
  }
}

void accumulate(Figures& f, const Cage& cage, const Probe& p, const double* w) {
  const std::size_t V = cage.vertexCount();
  double sum = 0.0;
  Vec3 y;
  for (std::size_t i = 0; i < V; ++i) {
    sum += w[i];
    y += w[i] * cage.vertices[i];
    f.minW = std::min(f.minW, w[i]);
  }
  f.unity = std::max(f.unity, std::fabs(sum - 1.0));
  f.linear = std::max(f.linear, norm(y - p.x) / cage.diagonal);
  if (p.kind != 0) return;
  const Triangle& t = cage.triangles[p.triangle];
  f.pointHat = 0.0;
  for (std::size_t i = 0; i < V; ++i) {
    double hat = 0.0;
    for (int k = 0; k < 3; ++k)
      if (t[std::size_t(k)] == i) hat += p.bary[k];
    f.pointHat = std::max(f.pointHat, std::fabs(w[i] - hat));
  }
  f.hat = std::max(f.hat, f.pointHat);
}

struct MedialFigures {
  double jump = 0.0;  // largest change of a weight between the two points of a pair
  std::size_t pairs = 0;
  Vec3 worst;         // the pair's midpoint
  double worstDepth = 0.0;  // voxels
};

// The largest change of a weight within each pair (p, p + 1) of points (pairs with a point
// outside skipped), where (the pair's midpoint) and, given depths (one a pair), how deep.
MedialFigures pairChanges(const HarmonicBakeFile& bake, const Cage& cage, const std::vector<Vec3>& points,
                          const std::vector<double>& depths) {
  const std::size_t V = cage.vertexCount();
  MedialFigures f;
  if (points.empty()) return f;
  HarmonicBindOptions options;
  options.threshold = 0.0;
  options.outside = OutsidePolicy::Defer;
  const HarmonicBinding bound = bindHarmonicPoints(bake, points, options);
  std::vector<double> a(V), b(V);
  for (std::size_t p = 0; p + 1 < points.size(); p += 2) {
    if ((bound.flags[p] | bound.flags[p + 1]) & kPointExtended) continue;
    for (std::size_t q = 0; q < 2; ++q) {
      std::vector<double>& row = q ? b : a;
      std::fill(row.begin(), row.end(), 0.0);
      for (auto k = bound.weights.offsets[p + q]; k < bound.weights.offsets[p + q + 1]; ++k) row[bound.weights.columns[k]] = bound.weights.values[k];
    }
    for (std::size_t i = 0; i < V; ++i)
      if (std::fabs(a[i] - b[i]) > f.jump) {
        f.jump = std::fabs(a[i] - b[i]);
        f.worst = 0.5 * (points[p] + points[p + 1]);
        if (!depths.empty()) f.worstDepth = depths[p / 2];
      }
    ++f.pairs;
  }
  return f;
}

// Lines crossing the medial surface of every convex cage edge (points equally near both faces,
// where the closest point jumps): pairs 2e-9 x diagonal apart across it, at depths 0.05 to 2.5
// voxels on the bisector, at 1/4, 1/2 and 3/4 of the edge.
MedialFigures medialProbes(const HarmonicBakeFile& bake, const Cage& cage) {
  const double h = bake.layout().voxelSize, eta = 1e-9 * cage.diagonal;
  const auto& T = cage.triangles;
  const auto inward = [&](std::size_t t) { return -1.0 * triangleNormal(cage.vertices[T[t][0]], cage.vertices[T[t][1]], cage.vertices[T[t][2]]); };
  std::vector<std::array<double, 4>> scratch;
  std::vector<Vec3> points;
  std::vector<double> depths;
  testing::forEachSharedEdge(cage, [&](std::size_t t1, std::size_t t2, const std::uint32_t* shared, std::uint32_t other2) {
    const Vec3 nA = inward(t1), nB = inward(t2);
    if (dot(nA, nB) > 0.999) return;  // coplanar halves of a quad
    // Convex: t2's third vertex lies on the inner side of t1's plane.
    if (!(dot(cage.vertices[other2] - cage.vertices[shared[0]], nA) > 0.0)) return;
    const Vec3 bisector = normalized(nA + nB), across = normalized(nA - nB);
    for (double along : {0.25, 0.5, 0.75}) {
      const Vec3 e = (1.0 - along) * cage.vertices[shared[0]] + along * cage.vertices[shared[1]];
      for (double depth : {0.05, 0.2, 0.5, 0.9, 1.3, 1.7, 2.1, 2.5}) {
        const Vec3 x = e + (depth * h) * bisector;
        if (windingNumber(cage.vertices, cage.triangles, x, scratch) < 0.5) continue;
        points.insert(points.end(), {x + eta * across, x - eta * across});
        depths.push_back(depth);
      }
    }
  });
  return pairChanges(bake, cage, points, depths);
}

// Lines that graze a re-entrant (270-degree) edge: for every re-entrant edge E and every face A
// whose inward normal ray from some point p of A meets E within 8 voxels (the blend's longest
// line) before anything else, pairs x = p + d n +- 1e-9 x diagonal sideways (the ray passes E
// on either side: the first hit jumps from E's walls to farther ones), d = 0.1 to 1.5 voxels.
// The one place the rule is not continuous by construction (docs/runtime.md).
MedialFigures grazeProbes(const HarmonicBakeFile& bake, const Cage& cage) {
  const double h = bake.layout().voxelSize, eta = 1e-9 * cage.diagonal, reach = 8.0 * h;
  const auto& T = cage.triangles;
  const auto& X = cage.vertices;
  const auto inward = [&](std::size_t t) { return -1.0 * triangleNormal(X[T[t][0]], X[T[t][1]], X[T[t][2]]); };
  std::vector<std::array<double, 4>> scratch;
  std::vector<Vec3> points;
  testing::forEachSharedEdge(cage, [&](std::size_t t1, std::size_t t2, const std::uint32_t* shared, std::uint32_t other2) {
    if (!(dot(X[other2] - X[shared[0]], inward(t1)) < -1e-9 * cage.diagonal)) return;  // not re-entrant
    const Vec3 dir = normalized(X[shared[1]] - X[shared[0]]);
    for (double along : {0.25, 0.5, 0.75}) {
      const Vec3 e = (1.0 - along) * X[shared[0]] + along * X[shared[1]];
      for (std::size_t a = 0; a < T.size(); ++a) {
        if (a == t1 || a == t2) continue;
        const Vec3 nA = inward(a);
        const double dist = dot(e - X[T[a][0]], nA);
        if (!(dist > h && dist < reach)) continue;
        const Vec3 p = e - dist * nA;
        Vec3 bary;
        if (norm(closestPointOnTriangle(p, X[T[a][0]], X[T[a][1]], X[T[a][2]], bary) - p) > 1e-9 * cage.diagonal) continue;
        if (std::fabs(thickness(cage, p, nA) - dist) > 1e-6 * cage.diagonal) continue;  // E is not what the ray meets first
        const Vec3 side = cross(dir, nA);
        if (norm(side) < 1e-3) continue;  // the edge runs along the ray
        const Vec3 u = normalized(side);
        for (double depth : {0.1, 0.5, 1.0, 1.5}) {
          const Vec3 x = p + (depth * h) * nA;
          if (windingNumber(X, T, x, scratch) < 0.5) continue;
          points.insert(points.end(), {x + eta * u, x - eta * u});
        }
      }
    }
  });
  return pairChanges(bake, cage, points, {});
}

void measureBake(const std::string& name, int resolution, const std::string& bakePath, std::size_t count) {
  const HarmonicBakeFile bake = HarmonicBakeFile::open(bakePath);
  TriangleMesh mesh{bake.metadata().cageVertices, bake.metadata().cageTriangles};
  const Cage cage = makeCage(std::move(mesh), bakePath);
  const std::size_t V = cage.vertexCount();
  const std::vector<Probe> ps = probes(cage, bake.layout().voxelSize, count, 17u + unsigned(resolution));
  std::vector<Vec3> xs;
  for (const Probe& p : ps) xs.push_back(p.x);
  HarmonicBindOptions options;
  options.threshold = 0.0;
  options.outside = OutsidePolicy::Defer;
  HarmonicBindReport report;
  const HarmonicBinding bound = bindHarmonicPoints(bake, xs, options, &report);
  // Mean value coordinates at the same points: an independent function that is also exact on the
  // cage, for how far from the hats any smooth interpolant is at these points (thin parts,
  // fast-changing hats).
  PolygonMesh pointsOnly;
  pointsOnly.points = xs;
  const BoundWeights mvc = bindMeanValue(cage, pointsOnly);
  Figures after, before, reference;
  std::vector<double> dense(V), raw(V), mv(V);
  std::size_t outside = 0, overBar = 0, overBarBoth = 0, worstFace = 0;
  double worstFaceMvc = 0.0;
  for (std::size_t p = 0; p < ps.size(); ++p) {
    if (bound.flags[p] & kPointExtended) {
      ++outside;
      continue;
    }
    std::fill(dense.begin(), dense.end(), 0.0);
    for (auto k = bound.weights.offsets[p]; k < bound.weights.offsets[p + 1]; ++k) dense[bound.weights.columns[k]] = bound.weights.values[k];
    accumulate(after, cage, ps[p], dense.data());
    if (ps[p].kind == 0) accumulateBeyondThin(after, cage, ps[p], dense.data());
    const double present = sampleBakeWeights(bake.samples(), xs[p], raw.data());
    for (double& r : raw) r /= present;
    accumulate(before, cage, ps[p], raw.data());
    std::fill(mv.begin(), mv.end(), 0.0);
    for (auto k = mvc.vertexWeights.offsets[p]; k < mvc.vertexWeights.offsets[p + 1]; ++k)
      mv[mvc.vertexWeights.columns[k]] = mvc.vertexWeights.values[k];
    accumulate(reference, cage, ps[p], mv.data());
    if (ps[p].kind == 0) accumulateBeyondThin(reference, cage, ps[p], mv.data());
    if (ps[p].kind == 0 && after.pointHat >= after.hat) worstFace = p, worstFaceMvc = reference.pointHat;
    if (ps[p].kind == 0 && after.pointHat > 1e-4) {
      ++overBar;
      if (reference.pointHat > 0.5e-4) ++overBarBoth;
    }
  }
  const MedialFigures medial = medialProbes(bake, cage), graze = grazeProbes(bake, cage);
  if (std::getenv("CAGEBAKE_BENCH_EXPLAIN")) {
    const Probe& w = ps[worstFace];
    const Triangle& t = cage.triangles[w.triangle];
    const Vec3 n = -1.0 * triangleNormal(cage.vertices[t[0]], cage.vertices[t[1]], cage.vertices[t[2]]);
    const Vec3 p0 = w.bary[0] * cage.vertices[t[0]] + w.bary[1] * cage.vertices[t[1]] + w.bary[2] * cage.vertices[t[2]];
    std::fprintf(stderr, "%s at %d: largest face error %.2e (mean value there %.2e) at %.2e x diagonal deep, cage %.3f voxels "
                 "thick along the normal there, closest point %.2e x diagonal from the face point, bary (%.4f %.4f %.4f)\n",
                 name.c_str(), resolution, after.hat, worstFaceMvc, norm(w.x - p0) / cage.diagonal,
                 thickness(cage, p0, n) / bake.layout().voxelSize, closestShift(cage, w.x, p0) / cage.diagonal, w.bary[0], w.bary[1], w.bary[2]);
  }
  if (std::getenv("CAGEBAKE_BENCH_EXPLAIN"))
    std::fprintf(stderr, "%s at %d: largest medial change at (%.17g, %.17g, %.17g), %.2f voxels deep\n", name.c_str(), resolution,
                 medial.worst.x, medial.worst.y, medial.worst.z, medial.worstDepth);
  std::printf("| %s | %d | %zu | %.1e / %.1e / %.1e | %.1e / %.1e | %zu / %zu | %.1e / %.1e | %.1e / %.1e | %.1e / %.1e | %.1e (%zu) | %.1e (%zu) | %zu | %zu / %zu |\n",
              name.c_str(), resolution, ps.size() - outside, after.hat, before.hat, reference.hat, after.beyondThin,
              reference.beyondThin, overBar, overBarBoth,
              after.minW, before.minW, after.unity, before.unity, after.linear, before.linear, medial.jump, medial.pairs, graze.jump, graze.pairs,
              report.nearSurface, report.blendCapped, outside);
}

double bestOf(int repeat, const std::function<void()>& f) {
  double best = HUGE_VAL;
  for (int r = 0; r < repeat; ++r) {
    const double t0 = now();
    f();
    best = std::min(best, now() - t0);
  }
  return best;
}

void timeBind(const std::string& name, const std::string& bakePath, const std::string& modelPath, int repeat) {
  const HarmonicBakeFile bake = HarmonicBakeFile::open(bakePath);
  const PolygonMesh model = readMesh(modelPath);
  std::vector<double> row(bake.vertexCount());
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    HarmonicBindReport report;
    const double bind = bestOf(repeat, [&] { bindHarmonic(bake, model, HarmonicBindOptions{}, &report); });
    const double plain =
        threads == 1 ? bestOf(repeat, [&] { for (const Vec3& x : model.points) sampleBakeWeights(bake.samples(), x, row.data()); }) : NAN;
    std::printf("| %s | %d | %zu | %zu | %.4f | %.4f |\n", name.c_str(), threads, model.points.size(), report.nearSurface, bind, plain);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = CAGEBAKE_BENCH_DATA_DIR, bakes = CAGEBAKE_BENCH_BAKE_DIR;
  int repeat = 5;
  std::size_t count = 1000;
  std::vector<std::string> cages;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--bakes" && i + 1 < argc) bakes = argv[++i];
    else if (a == "--repeat" && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else if (a == "--points" && i + 1 < argc) count = std::size_t(std::max(1, std::atoi(argv[++i])));
    else if (!a.empty() && a[0] != '-') cages.push_back(a);
    else {
      std::fprintf(stderr, "usage: %s [--data DIR] [--bakes DIR] [--repeat N] [--points N] [CAGE ...]\n", argv[0]);
      return 64;
    }
  }
  const bool qmvc = cages.empty();
  const char* models[] = {"Ogre", "ManHead", "SpikyBox", "WireSphere"};
  if (qmvc)
    for (const char* m : models) cages.push_back(data + "/" + m + "_Cage.obj");
  try {
    if (std::system(("mkdir -p " + quoted(bakes)).c_str()) != 0) throw std::runtime_error("cannot create " + bakes);
    std::printf("| cage | resolution | points inside | max \\|w - hat\\| on faces (bind / trilinear / mean value) | the same beyond the thin-part term (bind / mean value) | face points over 1e-4 "
                "(bind / of them mean value over 5e-5 too) | min w | max \\|sum w - 1\\| | max linear error / diagonal | "
                "largest change across convex edges' medial surfaces (pairs) | largest change where a line grazes a re-entrant edge "
                "(pairs) | near the surface | capped / outside |\n"
                "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
    for (const std::string& cagePath : cages) {
      if (!exists(cagePath)) {
        std::fprintf(stderr, "skipping %s: not found\n", cagePath.c_str());
        continue;
      }
      for (int resolution : {64, 128}) {
        const std::string bakePath = bakes + "/" + stem(cagePath) + "-" + std::to_string(resolution) + ".vdb";
        if (!exists(bakePath)) {
          const std::string cmd = std::string(CAGEBAKE_BIN) + " bake " + quoted(cagePath) + " -o " + quoted(bakePath) +
                                  " --resolution " + std::to_string(resolution) + " --quiet";
          if (std::system(cmd.c_str()) != 0) throw std::runtime_error("bake failed: " + cmd);
        }
        measureBake(stem(cagePath), resolution, bakePath, count);
      }
    }
    if (qmvc) {
      std::printf("\n| model (bake at 128) | threads | vertices | near the surface | bind (s) | plain trilinear sampling (s) |\n| --- | ---: | ---: | ---: | ---: | ---: |\n");
      for (const char* m : models) {
        const std::string bakePath = bakes + "/" + std::string(m) + "_Cage-128.vdb";
        if (exists(bakePath)) timeBind(m, bakePath, data + "/" + m + ".obj", repeat);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cagebake_bench_surface: %s\n", e.what());
    return 1;
  }
  return 0;
}
