// The synthetic adaptive bake (synthetic_adaptive_bake.h).
#include "synthetic_adaptive_bake.h"

#include <openvdb/tools/SignedFloodFill.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "cagebake/grids/cage.h"

namespace cagebake::testing {
namespace {

std::uint64_t mixHash(std::uint64_t h) {
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ull;
  return h ^ (h >> 33);
}

void makeCageOf(const SyntheticAdaptiveSpec& s, const Vec3& lo, const Vec3& hi, BakeMetadata& meta) {
  if (!s.prism) {
    for (int z = 0; z < 2; ++z)
      for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x) meta.cageVertices.push_back({x ? hi.x : lo.x, y ? hi.y : lo.y, z ? hi.z : lo.z});
    meta.cageTriangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                          {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
    return;
  }
  // An octagonal prism whose flat sides touch the box's sides (16 vertices, 28 triangles).
  const double cx = 0.5 * (lo.x + hi.x), cy = 0.5 * (lo.y + hi.y), r = 0.5 * (hi.x - lo.x) / std::cos(M_PI / 8);
  for (int z = 0; z < 2; ++z)
    for (int q = 0; q < 8; ++q) {
      const double t = (q + 0.5) * M_PI / 4;
      meta.cageVertices.push_back({cx + r * std::cos(t), cy + r * std::sin(t), z ? hi.z : lo.z});
    }
  for (std::uint32_t q = 0; q < 8; ++q) {
    const std::uint32_t n = (q + 1) % 8;
    meta.cageTriangles.push_back({q, n, 8 + n});
    meta.cageTriangles.push_back({q, 8 + n, 8 + q});
  }
  for (std::uint32_t q = 1; q < 7; ++q) {
    meta.cageTriangles.push_back({0, q + 1, q});
    meta.cageTriangles.push_back({8, 8 + q, 8 + q + 1});
  }
}

}  // namespace

float SyntheticAdaptiveBake::value(int l, std::int32_t i, std::int32_t j, std::int32_t k, std::size_t v) const {
  const auto it = nodeIndex[std::size_t(l)].find(pack(i, j, k));
  if (it == nodeIndex[std::size_t(l)].end()) throw std::logic_error("synthetic bake: node not stored");
  const AdaptiveBakeLevel& level = levels[std::size_t(l)];
  return level.values[v * level.nodes.size() + std::size_t(it->second)];
}

bool SyntheticAdaptiveBake::reference(const Vec3& x, double* out, int* levelOut) const {
  const BakeGridLayout& L = meta.layout;
  const double u[3] = {(x.x - L.origin.x) / L.voxelSize, (x.y - L.origin.y) / L.voxelSize, (x.z - L.origin.z) / L.voxelSize};
  const std::size_t V = vertexCount();
  const auto interpolate = [&](int l) {
    const double s = std::ldexp(1.0, -l);
    std::int32_t base[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
      const double b = std::floor(u[a] * s);
      base[a] = std::int32_t(b);
      f[a] = u[a] * s - b;
    }
    std::fill(out, out + V, 0.0);
    for (int c = 0; c < 8; ++c) {
      const double t = ((c & 1) ? f[0] : 1 - f[0]) * ((c & 2) ? f[1] : 1 - f[1]) * ((c & 4) ? f[2] : 1 - f[2]);
      for (std::size_t v = 0; v < V; ++v)
        out[v] += t * double(value(l, base[0] + (c & 1), base[1] + ((c >> 1) & 1), base[2] + (c >> 2), v));
    }
    if (levelOut) *levelOut = l;
  };
  for (int l = 0; l < spec.levels; ++l) {
    const double s = std::ldexp(1.0, -l);
    const auto cell = pack(std::int64_t(std::floor(u[0] * s)), std::int64_t(std::floor(u[1] * s)), std::int64_t(std::floor(u[2] * s)));
    if (u[0] < 0 || u[1] < 0 || u[2] < 0) return false;
    if (leafSet[std::size_t(l)].count(cell)) {
      interpolate(l);
      return true;
    }
  }
  // The exterior band: level-0 cells with every corner stored.
  const std::int64_t i = std::int64_t(std::floor(u[0])), j = std::int64_t(std::floor(u[1])), k = std::int64_t(std::floor(u[2]));
  for (int c = 0; c < 8; ++c)
    if (!nodeIndex[0].count(pack(i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2)))) return false;
  interpolate(0);
  return true;
}

bool SyntheticAdaptiveBake::balanced() const {
  for (int l = 0; l < spec.levels; ++l)
    for (const auto& [key, dummy] : leafSet[std::size_t(l)]) {
      (void)dummy;
      const std::int64_t c[3] = {std::int64_t(key & 0x1fffff), std::int64_t((key >> 21) & 0x1fffff), std::int64_t(key >> 42)};
      const double side = std::ldexp(1.0, l);
      for (int d = 0; d < 27; ++d) {
        const int dir[3] = {d % 3 - 1, (d / 3) % 3 - 1, d / 9 - 1};
        if (!dir[0] && !dir[1] && !dir[2]) continue;
        double q[3];
        for (int a = 0; a < 3; ++a) q[a] = (double(c[a]) + 0.5) * side + dir[a] * (0.5 * side + 0.5);
        for (int m = 0; m < spec.levels; ++m) {
          const double s = std::ldexp(1.0, -m);
          if (leafSet[std::size_t(m)].count(pack(std::int64_t(std::floor(q[0] * s)), std::int64_t(std::floor(q[1] * s)),
                                                 std::int64_t(std::floor(q[2] * s)))) &&
              std::abs(m - l) > 1)
            return false;
        }
      }
    }
  return true;
}

std::size_t SyntheticAdaptiveBake::storedSamples() const {
  std::size_t n = 0;
  for (const auto& level : levels) n += level.nodes.size();
  return n;
}

openvdb::FloatGrid::Ptr SyntheticAdaptiveBake::signedDistance() const {
  const BakeGridLayout& L = meta.layout;
  const double lo = spec.margin - 0.5, hi = spec.margin + spec.boxCells + 0.5, h = L.voxelSize;
  auto sdf = openvdb::FloatGrid::create(float(3 * h));
  sdf->setTransform(bakeTransform(L));
  sdf->setGridClass(openvdb::GRID_LEVEL_SET);
  auto acc = sdf->getAccessor();
  const double c = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  for (int k = std::max(0, spec.margin - 4); k <= std::min(L.dims[2] - 1, int(hi) + 4); ++k)
    for (int j = std::max(0, spec.margin - 4); j <= std::min(L.dims[1] - 1, int(hi) + 4); ++j)
      for (int i = std::max(0, spec.margin - 4); i <= std::min(L.dims[0] - 1, int(hi) + 4); ++i) {
        const double d[3] = {std::fabs(i - c) - half, std::fabs(j - c) - half, std::fabs(k - c) - half};
        const double outside = std::sqrt(std::pow(std::max(d[0], 0.0), 2) + std::pow(std::max(d[1], 0.0), 2) +
                                         std::pow(std::max(d[2], 0.0), 2));
        const double sd = outside + std::min(std::max({d[0], d[1], d[2]}), 0.0);
        if (std::fabs(sd) <= 3.0) acc.setValue(openvdb::Coord(i, j, k), float(sd * h));
      }
  openvdb::tools::signedFloodFill(sdf->tree());
  return sdf;
}

void SyntheticAdaptiveBake::write(const std::string& path, double pruneTolerance) const {
  writeAdaptiveBakeFile(path, meta, levels, signedDistance(), pruneTolerance);
}

SyntheticAdaptiveBake makeSyntheticAdaptiveBake(const SyntheticAdaptiveSpec& spec) {
  SyntheticAdaptiveBake b;
  b.spec = spec;
  const int L = spec.levels, C = 1 << (L - 1), a = spec.margin, e = spec.margin + spec.boxCells;
  if (spec.boxCells % C || spec.margin % C || spec.margin < 3) throw std::invalid_argument("synthetic bake: bad spec");
  BakeMetadata& m = b.meta;
  m.toolVersion = "synthetic";
  m.layout.resolution = spec.boxCells;
  m.layout.margin = spec.margin;
  m.layout.voxelSize = spec.voxelSize;
  m.layout.origin = spec.origin;
  const int D = e + spec.margin + 1;
  m.layout.dims = {D, D, D};
  const double h = spec.voxelSize;
  const Vec3 lo = spec.origin + (h * (a - 0.5)) * Vec3{1, 1, 1}, hi = spec.origin + (h * (e + 0.5)) * Vec3{1, 1, 1};
  makeCageOf(spec, lo, hi, m);
  m.cageFingerprint = cageFingerprint(m.cageVertices, m.cageTriangles);
  m.tolerance = 1e-6;
  m.residualTarget = 1e-9;
  m.tinyTheta = 1e-5;
  m.statsJson = "{}";
  const std::size_t V = m.cageVertices.size();

  // Leaves: split a cell of level l while its distance to the box boundary is < l x band.
  b.leafSet.resize(std::size_t(L));
  b.nodeIndex.resize(std::size_t(L));
  b.levels.resize(std::size_t(L));
  std::vector<std::array<std::int32_t, 4>> stack;  // level, I, J, K
  for (int k = a / C; k < e / C; ++k)
    for (int j = a / C; j < e / C; ++j)
      for (int i = a / C; i < e / C; ++i) stack.push_back({L - 1, i, j, k});
  while (!stack.empty()) {
    const auto [l, i, j, k] = stack.back();
    stack.pop_back();
    const int side = 1 << l;
    int d = 1 << 30;
    for (int c : {i, j, k}) d = std::min({d, c * side - a, e - (c + 1) * side});
    // An island: a deep coarsest cell split once, its neighbours coarsest leaves (every
    // corner of the split cell is then stored at the coarsest level too).
    // Also level-1 cells at distance band (their neighbours are level 0 or 1): level-0 islands.
    const bool island = spec.islands && L > 1 && (i + 2 * j + 3 * k) % 5 == 0 &&
                        ((l == L - 1 && d >= (L - 1) * spec.band + 2 * side) || (l == 1 && L > 2 && d == spec.band));
    if (!island && (l == 0 || d >= l * spec.band)) {
      b.leafSet[std::size_t(l)].emplace(SyntheticAdaptiveBake::pack(i, j, k), 0);
      continue;
    }
    for (int c = 0; c < 8; ++c) stack.push_back({l - 1, 2 * i + (c & 1), 2 * j + ((c >> 1) & 1), 2 * k + (c >> 2)});
  }
  // Nodes: leaf corners; level 0 also the exterior band. Sorted for a deterministic file.
  for (int l = 0; l < L; ++l) {
    std::vector<std::array<std::int32_t, 3>> nodes, leaves;
    for (const auto& [key, dummy] : b.leafSet[std::size_t(l)]) {
      (void)dummy;
      const std::int32_t c[3] = {std::int32_t(key & 0x1fffff), std::int32_t((key >> 21) & 0x1fffff), std::int32_t(key >> 42)};
      leaves.push_back({c[0], c[1], c[2]});
      for (int q = 0; q < 8; ++q) nodes.push_back({c[0] + (q & 1), c[1] + ((q >> 1) & 1), c[2] + (q >> 2)});
    }
    if (l == 0)
      for (int k = a - 2; k <= e + 2; ++k)
        for (int j = a - 2; j <= e + 2; ++j)
          for (int i = a - 2; i <= e + 2; ++i)
            if (i < a || j < a || k < a || i > e || j > e || k > e) nodes.push_back({i, j, k});
    const auto zyx = [](const std::array<std::int32_t, 3>& p, const std::array<std::int32_t, 3>& q) {
      return std::tie(p[2], p[1], p[0]) < std::tie(q[2], q[1], q[0]);
    };
    std::sort(nodes.begin(), nodes.end(), zyx);
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    std::sort(leaves.begin(), leaves.end(), zyx);
    AdaptiveBakeLevel& level = b.levels[std::size_t(l)];
    level.nodes = std::move(nodes);
    level.leaves = std::move(leaves);
    for (std::size_t n = 0; n < level.nodes.size(); ++n)
      b.nodeIndex[std::size_t(l)].emplace(SyntheticAdaptiveBake::pack(level.nodes[n][0], level.nodes[n][1], level.nodes[n][2]),
                                          std::int64_t(n));
  }
  // Linear data: f_0 = X, f_1 = Y, f_2 = Z, random linear, the last 1 - the others.
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  b.linear.assign(V, {0, 0, 0, 0});
  std::array<double, 4> rest{1, 0, 0, 0};
  for (std::size_t v = 0; v + 1 < V; ++v) {
    std::array<double, 4> c{};
    if (v < 3) {
      c[0] = -lo[int(v)] / (hi[int(v)] - lo[int(v)]);
      c[1 + v] = 1.0 / (hi[int(v)] - lo[int(v)]);
    } else {
      c[0] = 0.05;
      for (int q = 1; q < 4; ++q) c[std::size_t(q)] = 0.05 * uni(rng) / (hi.x - lo.x);
    }
    b.linear[v] = c;
    for (int q = 0; q < 4; ++q) rest[std::size_t(q)] -= c[std::size_t(q)];
  }
  b.linear[V - 1] = rest;
  // Values, coarsest level first: a hanging node interpolates the coarser leaf holding it.
  for (int l = L - 1; l >= 0; --l) {
    AdaptiveBakeLevel& level = b.levels[std::size_t(l)];
    const std::size_t N = level.nodes.size();
    level.values.assign(N * V, 0.0f);
    for (std::size_t n = 0; n < N; ++n) {
      const auto& p = level.nodes[n];
      const Vec3 x = spec.origin + (h * double(1 << l)) * Vec3{double(p[0]), double(p[1]), double(p[2])};
      if (!spec.random) {
        for (std::size_t v = 0; v < V; ++v) {
          const auto& c = b.linear[v];
          level.values[v * N + n] = float(c[0] + c[1] * x.x + c[2] * x.y + c[3] * x.z);
        }
        continue;
      }
      bool hanging = false;
      if (l + 1 < L) {
        // Level l + 1 leaves whose closed box holds the node (fine position 2^l p).
        std::int64_t lo3[3], hi3[3];
        for (int q = 0; q < 3; ++q) {
          hi3[q] = p[std::size_t(q)] >> 1;
          lo3[q] = (p[std::size_t(q)] & 1) ? hi3[q] : hi3[q] - 1;
        }
        for (std::int64_t K = lo3[2]; K <= hi3[2] && !hanging; ++K)
          for (std::int64_t J = lo3[1]; J <= hi3[1] && !hanging; ++J)
            for (std::int64_t I = lo3[0]; I <= hi3[0] && !hanging; ++I) {
              if (!b.leafSet[std::size_t(l + 1)].count(SyntheticAdaptiveBake::pack(I, J, K))) continue;
              const double f[3] = {0.5 * p[0] - double(I), 0.5 * p[1] - double(J), 0.5 * p[2] - double(K)};
              for (std::size_t v = 0; v < V; ++v) {
                double sum = 0.0;
                for (int c = 0; c < 8; ++c) {
                  const double t = ((c & 1) ? f[0] : 1 - f[0]) * ((c & 2) ? f[1] : 1 - f[1]) * ((c & 4) ? f[2] : 1 - f[2]);
                  if (t > 0)
                    sum += t * double(b.value(l + 1, std::int32_t(I + (c & 1)), std::int32_t(J + ((c >> 1) & 1)),
                                              std::int32_t(K + (c >> 2)), v));
                }
                level.values[v * N + n] = float(sum);
              }
              hanging = true;
            }
      }
      if (hanging) continue;
      const std::uint64_t key = SyntheticAdaptiveBake::pack(std::int64_t(p[0]) << l, std::int64_t(p[1]) << l, std::int64_t(p[2]) << l);
      for (std::size_t v = 0; v < V; ++v)
        level.values[v * N + n] = float(double(mixHash(key * 131 + v + spec.seed) >> 11) * 0x1.0p-53 * 2.0 - 1.0);
    }
  }
  return b;
}

}  // namespace cagebake::testing
