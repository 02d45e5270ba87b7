// Measurements and checks of a bake (bake_checks.h, docs/verify.md).
#include "cagebake/verify/bake_checks.h"

#include <nlohmann/json.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <array>
#include <sstream>

#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh.h"
#include "cagebake/grids/number_text.h"
#include "cagebake/grids/triangle_geometry.h"
#include "cagebake/runtime/level_corners.h"

namespace cagebake {
namespace {

Vec3 boxCentre(const Cage& cage) { return 0.5 * (cage.boundsMin + cage.boundsMax); }

// |sum_i w_i (v_i - c) - (x - c)| for one row of weights (float or double).
template <class T>
double linearResidual(const T* w, const std::vector<Vec3>& centred, const Vec3& xc) {
  Vec3 s;
  for (std::size_t i = 0; i < centred.size(); ++i) s += double(w[i]) * centred[i];
  return norm(s - xc);
}

std::vector<Vec3> centredVertices(const Cage& cage) {
  const Vec3 c = boxCentre(cage);
  std::vector<Vec3> out(cage.vertices.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = cage.vertices[i] - c;
  return out;
}

BakeCheck makeCheck(std::string key, std::string name, std::string quantity, double value, double threshold,
                    std::string where = {}, bool lowerBound = false) {
  return makeBakeCheck(std::move(key), std::move(name), std::move(quantity), value, threshold, std::move(where), lowerBound);
}

}  // namespace

BakeCheck makeBakeCheck(std::string key, std::string name, std::string quantity, double value, double threshold,
                        std::string where, bool lowerBound) {
  BakeCheck c;
  c.key = std::move(key);
  c.name = std::move(name);
  c.quantity = std::move(quantity);
  c.value = value;
  c.threshold = threshold;
  c.where = std::move(where);
  c.lowerBound = lowerBound;
  c.passed = lowerBound ? value >= threshold : value <= threshold;  // NaN fails either way
  return c;
}

std::string BakeCheck::failureText() const {
  return name + ": " + quantity + " = " + scientific(value) + (where.empty() ? "" : " " + where) +
         (lowerBound ? " is below " : " exceeds ") + scientific(threshold);
}

std::string scientific(double v, int digits) {
  return formatScientific(v, digits);  // std::scientific in the C locale, whatever the process's
}

std::string sampleText(const BakeGridTable& table, std::int64_t sample, int level) {
  if (sample < 0) return "(none)";
  const auto c = table.coordinates(sample);
  std::string text = "(" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " + std::to_string(c[2]) + ")";
  if (level > 0)
    text += " (level " + std::to_string(level) + " node (" + std::to_string(c[0] >> level) + ", " +
            std::to_string(c[1] >> level) + ", " + std::to_string(c[2] >> level) + "))";
  return text;
}

Cage cageOfBake(const BakeGridTable& table) {
  TriangleMesh mesh{table.metadata.cageVertices, table.metadata.cageTriangles};
  return makeCage(std::move(mesh), table.path);
}

namespace {

// Per cell (flat index of its smallest corner): 1 when the cage surface may touch the closed
// cell (a triangle's bounding box and plane meet it, with 1e-6 voxel of slack).
std::vector<std::uint8_t> surfaceCells(const BakeGridTable& t, const Cage& cage) {
  const BakeGridLayout& L = t.layout();
  std::vector<std::uint8_t> cut(std::size_t(L.dims[0]) * std::size_t(L.dims[1]) * std::size_t(L.dims[2]), 0);
  const auto index = [&](const Vec3& x) {
    return Vec3{(x.x - L.origin.x) / L.voxelSize, (x.y - L.origin.y) / L.voxelSize, (x.z - L.origin.z) / L.voxelSize};
  };
  constexpr double kSlack = 1e-6;
  for (const Triangle& tri : cage.triangles) {
    const Vec3 a = index(cage.vertices[tri[0]]), b = index(cage.vertices[tri[1]]), c = index(cage.vertices[tri[2]]);
    const Vec3 n = normalized(cross(b - a, c - a));
    std::int32_t lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::max(0, std::int32_t(std::floor(std::min({a[k], b[k], c[k]}) - kSlack)) - 0);
      hi[k] = std::min(L.dims[std::size_t(k)] - 1, std::int32_t(std::floor(std::max({a[k], b[k], c[k]}) + kSlack)));
    }
    const double support = 0.5 * (std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z)) + kSlack;
    for (std::int32_t k = lo[2]; k <= hi[2]; ++k)
      for (std::int32_t j = lo[1]; j <= hi[1]; ++j)
        for (std::int32_t i = lo[0]; i <= hi[0]; ++i)
          if (std::fabs(dot(n, Vec3{i + 0.5, j + 0.5, k + 0.5} - a)) <= support) cut[std::size_t(t.flatIndex(i, j, k))] = 1;
  }
  return cut;
}

// A band sample that trilinear sampling can read for a point inside the cage: a corner of a
// cell with an interior corner (any interior sample among its 26 neighbours) or of a cell the
// surface may touch. (The others, the ring the band's last fallback averages around features
// thinner than half a voxel, are read only for points outside.)
bool readableBandSample(const BakeGridTable& t, const std::vector<std::uint8_t>& cut, std::int64_t s) {
  const auto c = t.coordinates(s);
  const auto& d = t.layout().dims;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const std::int32_t i = c[0] + dx, j = c[1] + dy, k = c[2] + dz;
        const std::int64_t r = t.rowAt(i, j, k);
        if (r >= 0 && t.rowInside[std::size_t(r)]) return true;
        // The cell whose smallest corner is (i, j, k) has s as a corner when dx, dy, dz <= 0.
        if (dx <= 0 && dy <= 0 && dz <= 0 && i >= 0 && j >= 0 && k >= 0 && i < d[0] && j < d[1] && k < d[2] &&
            cut[std::size_t(t.flatIndex(i, j, k))])
          return true;
      }
  return false;
}

// One exterior-band sample's figures into f (sum, linear precision, range).
void measureBandSample(const BakeGridTable& t, std::int64_t r, const std::vector<Vec3>& centred, const Vec3& centre,
                       double diagonal, const std::vector<std::uint8_t>& cut, SampleFigures& f) {
  const float* w = t.row(r);
  const std::int64_t s = t.rowSample[std::size_t(r)];
  if (f.bandSamples++ == 0) f.bandMinWeight = f.bandMaxWeight = w[0];
  double sum = 0.0;
  for (std::size_t i = 0; i < t.vertexCount; ++i) {
    sum += w[i];
    f.bandMinWeight = std::min(f.bandMinWeight, double(w[i]));
    f.bandMaxWeight = std::max(f.bandMaxWeight, double(w[i]));
  }
  const double unity = std::abs(sum - 1.0);
  if (!(unity <= f.bandMaxUnityError)) f.bandMaxUnityError = unity, f.worstBandUnitySample = s;
  const double linear = linearResidual(w, centred, t.position(s) - centre) / diagonal;
  if (!readableBandSample(t, cut, s)) {
    f.bandUnreadMaxLinearError = std::max(f.bandUnreadMaxLinearError, linear);
    return;
  }
  ++f.bandReadableSamples;
  if (!(linear <= f.bandMaxLinearError)) f.bandMaxLinearError = linear, f.worstBandLinearSample = s;
}

}  // namespace

namespace {

// Barycentric coordinates of x in the tetrahedral cage (its 4 vertices; Cramer's rule).
std::array<double, 4> tetBarycentric(const Cage& cage, const Vec3& x) {
  const Vec3 &a = cage.vertices[0], &b = cage.vertices[1], &c = cage.vertices[2], &d = cage.vertices[3];
  const double volume = dot(b - a, cross(c - a, d - a));
  const double lb = dot(x - a, cross(c - a, d - a)) / volume, lc = dot(b - a, cross(x - a, d - a)) / volume,
               ld = dot(b - a, cross(c - a, x - a)) / volume;
  return {1.0 - lb - lc - ld, lb, lc, ld};
}

// One interior sample's figures (stored weights w at world position x) into f and its level's.
struct InteriorMeasure {
  const std::vector<Vec3>& centred;
  Vec3 centre;
  const Cage& cage;
  SampleFigures& f;

  void operator()(const float* w, std::size_t V, const Vec3& x, std::int64_t s, int level, LevelSampleFigures& lf) const {
    if (lf.interiorSamples++ == 0) lf.minWeight = lf.maxWeight = w[0];
    ++f.interiorSamples;
    double sum = 0.0;
    for (std::size_t i = 0; i < V; ++i) {
      const double v = w[i];
      sum += v;
      if (!(v >= f.minWeight)) f.minWeight = v, f.minWeightSample = s, f.minWeightVertex = i, f.minWeightLevel = level;
      if (!(v <= f.maxWeight)) f.maxWeight = v, f.maxWeightSample = s, f.maxWeightVertex = i, f.maxWeightLevel = level;
      lf.minWeight = std::min(lf.minWeight, v);
      lf.maxWeight = std::max(lf.maxWeight, v);
    }
    const double unity = std::abs(sum - 1.0);
    if (!(unity <= f.maxUnityError)) f.maxUnityError = unity, f.worstUnitySample = s, f.worstUnityLevel = level;
    if (!(unity <= lf.maxUnityError)) lf.maxUnityError = unity;
    const double linear = linearResidual(w, centred, x - centre) / cage.diagonal;
    f.linearErrors.push_back(linear);
    if (!(linear <= f.maxLinearError)) f.maxLinearError = linear, f.worstLinearSample = s, f.worstLinearLevel = level;
    if (!(linear <= lf.maxLinearError)) lf.maxLinearError = linear;
    if (f.tetrahedron) {
      const auto lambda = tetBarycentric(cage, x);
      for (std::size_t i = 0; i < 4; ++i) {
        const double e = std::abs(double(w[i]) - lambda[i]);
        if (!(e <= f.maxBarycentricError))
          f.maxBarycentricError = e, f.worstBarycentricSample = s, f.worstBarycentricLevel = level;
      }
    }
  }
};

}  // namespace

SampleFigures measureSamples(const BakeGridTable& t, const Cage& cage) {
  SampleFigures f;
  const std::size_t V = t.vertexCount;
  const std::vector<Vec3> centred = centredVertices(cage);
  const Vec3 centre = boxCentre(cage);
  const double diagonal = cage.diagonal;
  f.valuedSamples = std::size_t(t.rows());
  f.tetrahedron = V == 4 && cage.triangles.size() == 4;
  const std::vector<std::uint8_t> cut = surfaceCells(t, cage);
  f.minWeight = std::numeric_limits<double>::infinity();
  f.maxWeight = -std::numeric_limits<double>::infinity();
  const InteriorMeasure interior{centred, centre, cage, f};
  f.levels.resize(std::size_t(t.levels()));
  LevelSampleFigures& fine = f.levels[0];
  fine.storedSamples = std::size_t(t.rows());
  for (std::int64_t r = 0; r < t.rows(); ++r) {
    const float* w = t.row(r);
    for (std::size_t i = 0; i < V; ++i)
      if (!std::isfinite(w[i])) ++f.nonFinite;
    if (!t.rowInside[std::size_t(r)]) {
      measureBandSample(t, r, centred, centre, diagonal, cut, f);
      continue;
    }
    const std::int64_t s = t.rowSample[std::size_t(r)];
    interior(w, V, t.position(s), s, 0, fine);
  }
  // Coarse levels: every stored node is a node of the solved field inside the cage (the band is
  // level 0's), checked as an interior sample whatever cage.sdf's sign there.
  for (const BakeLevelTable& level : t.coarse) {
    LevelSampleFigures& lf = f.levels[std::size_t(level.level)];
    lf.level = level.level;
    lf.storedSamples = std::size_t(level.rows());
    for (std::int64_t r = 0; r < level.rows(); ++r) {
      const float* w = level.row(r);
      for (std::size_t i = 0; i < V; ++i)
        if (!std::isfinite(w[i])) ++f.nonFinite;
      const auto c = level.fineCoordinates(r);
      const std::int64_t s = t.flatIndex(c[0], c[1], c[2]);
      interior(w, V, t.position(s), s, level.level, lf);
    }
  }
  f.valuedSamples = 0;
  for (const LevelSampleFigures& lf : f.levels) f.valuedSamples += lf.storedSamples;
  if (f.interiorSamples == 0) f.minWeight = f.maxWeight = 0.0;
  return f;
}

namespace {

// The level-k leaf cell whose closed box holds fine sample p (lowest key first), or false.
bool leafHolding(const BakeLevelTable& level, const std::array<std::int32_t, 3>& p, std::array<std::int32_t, 3>& leaf) {
  const int k = level.level, side = 1 << k;
  std::int32_t lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    hi[a] = p[std::size_t(a)] >> k;
    lo[a] = (p[std::size_t(a)] & (side - 1)) == 0 ? hi[a] - 1 : hi[a];
  }
  for (std::int32_t z = lo[2]; z <= hi[2]; ++z)
    for (std::int32_t y = lo[1]; y <= hi[1]; ++y)
      for (std::int32_t x = lo[0]; x <= hi[0]; ++x)
        if (level.isLeaf(x, y, z)) {
          leaf = {x, y, z};
          return true;
        }
  return false;
}

// Level k's trilinear field at fine sample p inside its leaf cell `leaf` into out[0 .. V).
void coarseField(const BakeLevelTable& level, const std::array<std::int32_t, 3>& leaf, const std::array<std::int32_t, 3>& p,
                 std::vector<double>& out) {
  const double side = double(1 << level.level);
  double f[3];
  for (int a = 0; a < 3; ++a) f[a] = (p[std::size_t(a)] - (double(leaf[std::size_t(a)]) * side)) / side;
  std::fill(out.begin(), out.end(), 0.0);
  for (int c = 0; c < 8; ++c) {
    const double t = ((c & 1) ? f[0] : 1.0 - f[0]) * ((c & 2) ? f[1] : 1.0 - f[1]) * ((c & 4) ? f[2] : 1.0 - f[2]);
    if (!(t > 0.0)) continue;
    const std::int64_t r = level.rowAt(leaf[0] + (c & 1), leaf[1] + ((c >> 1) & 1), leaf[2] + (c >> 2));
    const float* w = level.row(r);  // every leaf corner is stored (loadBakeGrids checks it)
    for (std::size_t i = 0; i < out.size(); ++i) out[i] += t * double(w[i]);
  }
}

struct NodeJump {
  double jump = -1.0;  // < 0: in no coarser leaf
  std::size_t vertex = 0;
  int coarseLevel = 0;
  bool coincident = false;
};

// One stored node (level j, fine sample p, weights w) against every coarser level holding it.
NodeJump nodeJump(const BakeGridTable& t, int j, const std::array<std::int32_t, 3>& p, const float* w,
                  std::vector<double>& field) {
  NodeJump out;
  for (const BakeLevelTable& level : t.coarse) {
    if (level.level <= j) continue;
    std::array<std::int32_t, 3> leaf;
    if (!leafHolding(level, p, leaf)) continue;
    coarseField(level, leaf, p, field);
    const int mask = (1 << level.level) - 1;
    const bool coincident = !(p[0] & mask) && !(p[1] & mask) && !(p[2] & mask);
    for (std::size_t i = 0; i < field.size(); ++i) {
      const double d = std::abs(double(w[i]) - field[i]);
      if (!(d <= out.jump)) out.jump = d, out.vertex = i, out.coarseLevel = level.level, out.coincident = coincident;
    }
    if (out.jump < 0.0) out.jump = 0.0, out.coarseLevel = level.level, out.coincident = coincident;  // V = 0
  }
  return out;
}

}  // namespace

int sampleLevel(const BakeGridTable& t, const std::array<std::int32_t, 3>& p, std::vector<double>& w) {
  const std::int64_t r = t.rowAt(p[0], p[1], p[2]);
  if (r >= 0 && t.rowInside[std::size_t(r)]) {
    w.assign(t.row(r), t.row(r) + t.vertexCount);
    return 0;
  }
  for (const BakeLevelTable& level : t.coarse) {
    std::array<std::int32_t, 3> leaf;
    if (!leafHolding(level, p, leaf)) continue;
    w.resize(t.vertexCount);
    coarseField(level, leaf, p, w);
    return level.level;
  }
  return -1;
}

InterfaceFigures measureInterfaces(const BakeGridTable& t) {
  InterfaceFigures f;
  if (t.coarse.empty()) return f;
  for (int j = 0; j + 1 < t.levels(); ++j) {
    const BakeLevelTable* level = j == 0 ? nullptr : &t.coarse[std::size_t(j - 1)];
    const std::int64_t rows = j == 0 ? t.rows() : level->rows();
    std::vector<NodeJump> jumps(static_cast<std::size_t>(rows));
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, rows, 1024), [&](const tbb::blocked_range<std::int64_t>& range) {
      std::vector<double> field(t.vertexCount);
      for (std::int64_t r = range.begin(); r < range.end(); ++r) {
        const std::array<std::int32_t, 3> p = j == 0 ? t.coordinates(t.rowSample[std::size_t(r)]) : level->fineCoordinates(r);
        jumps[std::size_t(r)] = nodeJump(t, j, p, j == 0 ? t.row(r) : level->row(r), field);
      }
    });
    for (std::int64_t r = 0; r < rows; ++r) {  // in row order: deterministic
      const NodeJump& n = jumps[std::size_t(r)];
      if (n.jump < 0.0) continue;
      ++f.comparedNodes;
      (n.coincident ? f.coincidentNodes : f.hangingNodes) += 1;
      if (!(n.jump <= f.maxJump)) {
        const auto p = j == 0 ? t.coordinates(t.rowSample[std::size_t(r)]) : level->fineCoordinates(r);
        f.maxJump = n.jump, f.worstSample = t.flatIndex(p[0], p[1], p[2]), f.worstLevel = j, f.worstCoarseLevel = n.coarseLevel,
        f.worstVertex = n.vertex;
      }
    }
  }
  return f;
}

std::vector<InterfaceProbe> interfaceProbes(const BakeGridTable& t, std::size_t count, unsigned seed) {
  std::vector<InterfaceProbe> out;
  std::size_t leaves = 0;
  for (const BakeLevelTable& level : t.coarse) leaves += level.leafKeys.size();
  if (leaves == 0 || count == 0) return out;
  std::mt19937 random(seed);
  const auto unit = [&random] { return (double(random()) + 0.5) / 4294967296.0; };  // (0, 1)
  const BakeGridLayout& L = t.layout();
  for (std::size_t attempt = 0; attempt < 32 * count && out.size() < count; ++attempt) {
    std::size_t pick = std::size_t(random()) % leaves;
    const BakeLevelTable* level = nullptr;
    for (const BakeLevelTable& l : t.coarse) {
      if (pick < l.leafKeys.size()) {
        level = &l;
        break;
      }
      pick -= l.leafKeys.size();
    }
    const auto c = BakeLevelTable::unpack(level->leafKeys[pick]);
    const int face = int(random() % 6u), axis = face >> 1, side = face & 1;
    std::array<std::int32_t, 3> across = c;
    across[std::size_t(axis)] += side ? 1 : -1;
    if (level->isLeaf(across[0], across[1], across[2])) continue;  // the same level on both sides
    double u[3] = {unit(), unit(), unit()};
    u[axis] = side ? 1.0 : 0.0;
    const double h = std::ldexp(L.voxelSize, level->level);
    InterfaceProbe probe;
    probe.point = {L.origin.x + h * (c[0] + u[0]), L.origin.y + h * (c[1] + u[1]), L.origin.z + h * (c[2] + u[2])};
    double n[3] = {0, 0, 0};
    n[axis] = side ? 1.0 : -1.0;
    probe.normal = {n[0], n[1], n[2]};
    probe.coarseLevel = level->level;
    out.push_back(probe);
  }
  return out;
}

ResidualFigures measureResiduals(const BakeGridTable& t, double maxResidual) {
  ResidualFigures r;
  r.residualTarget = t.metadata.residualTarget;
  r.threshold = maxResidual >= 0.0 ? maxResidual : r.residualTarget;
  r.maxResidual = t.metadata.maxResidual;
  const nlohmann::json stats = nlohmann::json::parse(t.metadata.statsJson, nullptr, false);
  if (stats.is_object() && stats.contains("residual_per_vertex") && stats["residual_per_vertex"].is_array() &&
      stats["residual_per_vertex"].size() == t.vertexCount) {
    r.perVertexKnown = true;
    for (const auto& x : stats["residual_per_vertex"]) r.residualPerVertex.push_back(x.is_number() ? x.get<double>() : NAN);
    for (std::size_t v = 0; v < r.residualPerVertex.size(); ++v)
      if (!(r.residualPerVertex[v] <= r.threshold)) r.unconverged.push_back(v);
  }
  return r;
}

namespace {

// Version 2: the finest level whose cell at x has every needed corner, by the runtime's own
// lookup (level_corners.h: what bind samples), -1 when none; raw gets sum t_c w_c / sum t_c.
int adaptiveCell(const BakeGridTable& t, const Vec3& x, std::vector<double>& raw) {
  const BakeGridLayout& L = t.layout();
  const double u[3] = {(x.x - L.origin.x) / L.voxelSize, (x.y - L.origin.y) / L.voxelSize, (x.z - L.origin.z) / L.voxelSize};
  LevelCorners c;
  const int picked = levelCorners(u, t, L.dims, t.coarse, c);
  if (picked < 0) return -1;
  const BakeLevelTable* coarse = picked > 0 ? &t.coarse[std::size_t(picked - 1)] : nullptr;
  const std::size_t V = t.vertexCount;
  std::fill(raw.begin(), raw.end(), 0.0);
  for (int k = 0; k < c.n; ++k) {
    const float* w = coarse ? coarse->row(c.rows[k]) : t.row(c.rows[k]);
    for (std::size_t i = 0; i < V; ++i) raw[i] += c.t[k] * double(w[i]);
  }
  return coarse ? coarse->level : 0;
}

}  // namespace

int trilinearWeights(const BakeGridTable& t, const Vec3& x, std::vector<double>& raw, std::vector<double>& normalised) {
  const std::size_t V = t.vertexCount;
  const BakeGridLayout& L = t.layout();
  raw.assign(V, 0.0);
  normalised.assign(V, 0.0);
  if (!t.coarse.empty() && adaptiveCell(t, x, raw) >= 0) {
    double sum = 0.0;
    for (double w : raw) sum += w;
    if (sum != 0.0 && std::isfinite(sum))
      for (std::size_t i = 0; i < V; ++i) normalised[i] = raw[i] / sum;
    return 8;
  }
  raw.assign(V, 0.0);
  const double u[3] = {(x.x - L.origin.x) / L.voxelSize, (x.y - L.origin.y) / L.voxelSize, (x.z - L.origin.z) / L.voxelSize};
  std::int32_t base[3];
  double frac[3];
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor(u[a]);
    if (!(f > -2.0 && f < double(L.dims[std::size_t(a)]) + 1.0)) return 0;  // off the grid (NaN too)
    base[a] = std::int32_t(f);
    frac[a] = u[a] - f;
  }
  int valued = 0;
  for (int corner = 0; corner < 8; ++corner) {
    const int di = corner & 1, dj = (corner >> 1) & 1, dk = (corner >> 2) & 1;
    const double weight = (di ? frac[0] : 1.0 - frac[0]) * (dj ? frac[1] : 1.0 - frac[1]) * (dk ? frac[2] : 1.0 - frac[2]);
    const std::int64_t r = t.rowAt(base[0] + di, base[1] + dj, base[2] + dk);
    if (r < 0) continue;
    ++valued;
    const float* w = t.row(r);
    for (std::size_t i = 0; i < V; ++i) raw[i] += weight * double(w[i]);
  }
  double sum = 0.0;
  for (double w : raw) sum += w;
  if (valued > 0 && sum != 0.0 && std::isfinite(sum))
    for (std::size_t i = 0; i < V; ++i) normalised[i] = raw[i] / sum;
  return valued;
}

bool insideCage(const Cage& cage, const Vec3& x) { return windingNumber(cage.vertices, cage.triangles, x) > 0.5; }

ModelFigures measureModel(const BakeGridTable& t, const Cage& cage, const std::string& file, const std::vector<Vec3>& points,
                          const BoundRows& bound) {
  ModelFigures m;
  m.file = file;
  m.points = points.size();
  const std::vector<Vec3> centred = centredVertices(cage);
  const Vec3 centre = boxCentre(cage);
  const bool haveRows = bound.weights && bound.flags && bound.weights->rows() == points.size() && bound.flags->size() == points.size();
  // Per point: 0 outside, 1 inside without data, 2 covered (linear error and raw unity set).
  std::vector<std::uint8_t> state(points.size(), 0);
  std::vector<double> linear(points.size(), 0.0), unity(points.size(), 0.0), lowest(points.size(), 0.0), sums(points.size(), 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<double> raw, normalised;
    for (std::size_t p = r.begin(); p < r.end(); ++p) {
      const bool inside = haveRows ? !((*bound.flags)[p] & kPointExtended) : insideCage(cage, points[p]);
      if (!inside) continue;
      if (trilinearWeights(t, points[p], raw, normalised) == 0) {
        state[p] = 1;
        continue;
      }
      state[p] = 2;
      double sum = 0.0;
      for (double w : raw) sum += w;
      unity[p] = std::abs(sum - 1.0);
      if (haveRows) {
        const SparseRows& w = *bound.weights;
        std::fill(normalised.begin(), normalised.end(), 0.0);
        double total = 0.0;
        for (auto k = w.offsets[p]; k < w.offsets[p + 1]; ++k) normalised[w.columns[k]] = w.values[k], total += w.values[k];
        sums[p] = std::abs(total - 1.0);
      }
      lowest[p] = *std::min_element(normalised.begin(), normalised.end());
      linear[p] = linearResidual(normalised.data(), centred, points[p] - centre) / cage.diagonal;
    }
  });
  bool firstSet = false;
  for (std::size_t p = 0; p < points.size(); ++p) {
    if (state[p] < 2) {
      (state[p] == 0 ? m.outside : m.withoutData) += 1;
      if (!firstSet) m.firstUncovered = p, firstSet = true;
      continue;
    }
    if (!(linear[p] <= m.maxLinearError)) m.maxLinearError = linear[p], m.worstLinearPoint = p;
    if (!(unity[p] <= m.maxRawUnityError)) m.maxRawUnityError = unity[p];
    if (!(lowest[p] >= m.minWeight)) m.minWeight = lowest[p], m.minWeightPoint = p;
    if (!(sums[p] <= m.maxUnityError)) m.maxUnityError = sums[p];
  }
  m.outsideFraction = m.points ? double(m.outside + m.withoutData) / double(m.points) : 0.0;
  return m;
}

std::vector<Vec3> testPoseDisplacement(const Cage& cage, int pose) {
  std::mt19937 random(20240601u + 7919u * unsigned(pose));
  const auto uniform = [&random](double lo, double hi) { return lo + (hi - lo) * (double(random()) / 4294967296.0); };
  Vec3 frequency[3];
  double phase[3];
  for (int a = 0; a < 3; ++a) {
    Vec3 dir{uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)};
    if (norm(dir) < 1e-3) dir = {1, 0, 0};
    frequency[a] = uniform(0.5, 1.5) * normalized(dir);
    phase[a] = uniform(0.0, 2.0 * M_PI);
  }
  const Vec3 centre = boxCentre(cage);
  std::vector<Vec3> d(cage.vertices.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    const Vec3 q = (1.0 / cage.diagonal) * (cage.vertices[i] - centre);
    double c[3];
    for (int a = 0; a < 3; ++a) c[a] = 0.1 * cage.diagonal * std::sin(2.0 * M_PI * dot(frequency[a], q) + phase[a]);
    d[i] = {c[0], c[1], c[2]};
  }
  return d;
}

GoldenFigures compareWithGolden(const BakeGridTable& t, const BakeGridTable& g, const Cage& cage) {
  if (g.metadata.cageFingerprint != t.metadata.cageFingerprint || g.vertexCount != t.vertexCount)
    throw Error(ExitCode::DataError, g.path,
                "the golden bake is of another cage (fingerprint " + g.metadata.cageFingerprint + ", " + t.path +
                    " has " + t.metadata.cageFingerprint + ")",
                "compare against a bake of the same rest cage");
  GoldenFigures f;
  f.file = g.path;
  const BakeGridLayout &a = t.layout(), &b = g.layout();
  // Version 2 (either bake): compared through the runtime rule (trilinearWeights), not sample by sample.
  f.sameLayout = a.voxelSize == b.voxelSize && a.origin == b.origin && a.dims == b.dims && t.coarse.empty() && g.coarse.empty();
  const std::size_t V = t.vertexCount;
  f.poses = kGoldenPoses;
  std::vector<std::vector<Vec3>> poses;
  for (int p = 0; p < kGoldenPoses; ++p) poses.push_back(testPoseDisplacement(cage, p));

  struct RowResult {
    bool common = false;
    double maxDiff = 0.0, sumSquares = 0.0;
    std::size_t worstVertex = 0;
    double maxDeform = 0.0, deformSquares = 0.0;
    int worstPose = 0;
  };
  // Rows: level 0's, then every coarse level's stored nodes (version 2), all interior.
  struct Item {
    std::int64_t sample;
    const float* w;
  };
  std::vector<Item> items;
  for (std::int64_t r = 0; r < t.rows(); ++r)
    if (t.rowInside[std::size_t(r)]) items.push_back({t.rowSample[std::size_t(r)], t.row(r)});
  for (const BakeLevelTable& level : t.coarse)
    for (std::int64_t r = 0; r < level.rows(); ++r) {
      const auto c = level.fineCoordinates(r);
      items.push_back({t.flatIndex(c[0], c[1], c[2]), level.row(r)});
    }
  const std::int64_t itemCount = std::int64_t(items.size());
  std::vector<RowResult> results(items.size());
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, itemCount, 256), [&](const tbb::blocked_range<std::int64_t>& range) {
    std::vector<double> raw, normalised, golden(V);
    for (std::int64_t r = range.begin(); r < range.end(); ++r) {
      const std::int64_t s = items[std::size_t(r)].sample;
      if (f.sameLayout) {
        const std::int32_t gr = g.rowOfSample[std::size_t(s)];
        if (gr < 0 || !g.rowInside[std::size_t(gr)]) continue;
        const float* gw = g.row(gr);
        for (std::size_t i = 0; i < V; ++i) golden[i] = gw[i];
      } else {
        if (trilinearWeights(g, t.position(s), raw, normalised) != 8) continue;
        golden = normalised;
      }
      RowResult& out = results[std::size_t(r)];
      out.common = true;
      const float* w = items[std::size_t(r)].w;
      for (std::size_t i = 0; i < V; ++i) {
        const double d = std::abs(double(w[i]) - golden[i]);
        out.sumSquares += d * d;
        if (!(d <= out.maxDiff)) out.maxDiff = d, out.worstVertex = i;
      }
      for (int p = 0; p < kGoldenPoses; ++p) {
        Vec3 delta;
        for (std::size_t i = 0; i < V; ++i) delta += (double(w[i]) - golden[i]) * poses[std::size_t(p)][i];
        const double d = norm(delta) / cage.diagonal;
        out.deformSquares += d * d;
        if (!(d <= out.maxDeform)) out.maxDeform = d, out.worstPose = p;
      }
    }
  });
  double sumSquares = 0.0, deformSquares = 0.0;
  for (std::int64_t r = 0; r < itemCount; ++r) {
    const RowResult& x = results[std::size_t(r)];
    if (!x.common) {
      ++f.skippedSamples;
      continue;
    }
    ++f.commonSamples;
    sumSquares += x.sumSquares;
    deformSquares += x.deformSquares;
    const std::int64_t s = items[std::size_t(r)].sample;
    if (!(x.maxDiff <= f.maxWeightDifference)) f.maxWeightDifference = x.maxDiff, f.worstSample = s, f.worstVertex = x.worstVertex;
    if (!(x.maxDeform <= f.maxDeformationDifference))
      f.maxDeformationDifference = x.maxDeform, f.worstDeformationSample = s, f.worstPose = x.worstPose;
  }
  if (f.commonSamples > 0) {
    f.rmsWeightDifference = std::sqrt(sumSquares / (double(f.commonSamples) * double(V)));
    f.rmsDeformationDifference = std::sqrt(deformSquares / (double(f.commonSamples) * kGoldenPoses));
  }
  return f;
}

std::vector<BakeCheck> sampleChecks(const BakeGridTable& t, const SampleFigures& s, const BakeThresholds& th) {
  std::vector<BakeCheck> c;
  c.push_back(makeCheck("finite_weights", "finite weights", "stored weights that are NaN or infinite", double(s.nonFinite), 0.0));
  c.push_back(makeCheck("partition_of_unity", "partition of unity", "max |sum w - 1|", s.maxUnityError, th.maxUnityError,
                        "at sample " + sampleText(t, s.worstUnitySample, s.worstUnityLevel)));
  c.push_back(makeCheck("min_weight", "min weight", "min w_i", s.minWeight, th.minWeight,
                        "at sample " + sampleText(t, s.minWeightSample, s.minWeightLevel) + " (vertex " +
                            std::to_string(s.minWeightVertex) + ")",
                        true));
  c.push_back(makeCheck("max_weight", "max weight", "max w_i", s.maxWeight, th.maxWeight,
                        "at sample " + sampleText(t, s.maxWeightSample, s.maxWeightLevel) + " (vertex " +
                            std::to_string(s.maxWeightVertex) + ")"));
  c.push_back(makeCheck("linear_precision", "linear precision", "max |sum w v - x| / diagonal", s.maxLinearError,
                        th.maxLinearError, "at sample " + sampleText(t, s.worstLinearSample, s.worstLinearLevel)));
  if (s.tetrahedron)
    c.push_back(makeCheck("tetrahedron_barycentric", "tetrahedron barycentric", "max |w_i - lambda_i|", s.maxBarycentricError,
                          th.maxBarycentricError, "at sample " + sampleText(t, s.worstBarycentricSample, s.worstBarycentricLevel)));
  c.push_back(makeCheck("band_partition_of_unity", "band partition of unity", "max |sum w - 1| at band samples",
                        s.bandMaxUnityError, th.maxBandUnityError, "at sample " + sampleText(t, s.worstBandUnitySample)));
  c.push_back(makeCheck("band_linear_precision", "band linear precision", "max |sum w v - x| / diagonal at band samples read from inside",
                        s.bandMaxLinearError, th.maxBandLinearError, "at sample " + sampleText(t, s.worstBandLinearSample)));
  if (s.interiorSamples == 0)
    c.push_back(makeCheck("interior_samples", "interior samples", "interior samples", 0.0, 1.0, "", true));
  return c;
}

std::vector<BakeCheck> interfaceChecks(const BakeGridTable& t, const InterfaceFigures& f, const BakeThresholds& th) {
  std::vector<BakeCheck> c;
  c.push_back(makeCheck("interface_continuity", "interface continuity",
                        "max |w_i - coarser level's field| at nodes on level interfaces", f.maxJump, th.maxInterfaceJump,
                        f.worstSample < 0 ? std::string()
                                          : "at sample " + sampleText(t, f.worstSample, f.worstLevel) + " against level " +
                                                std::to_string(f.worstCoarseLevel) + " (vertex " + std::to_string(f.worstVertex) + ")"));
  return c;
}

std::vector<BakeCheck> residualChecks(const ResidualFigures& r) {
  std::vector<BakeCheck> c;
  c.push_back(makeCheck("residual", "residual", "max residual", r.maxResidual, r.threshold));
  if (!r.perVertexKnown) {
    c.push_back(makeCheck("convergence", "convergence", "cage vertices above the residual target", NAN, 0.0,
                          "(solver_stats.residual_per_vertex is missing)"));
  } else {
    std::string where;
    for (std::size_t k = 0; k < r.unconverged.size() && k < 5; ++k)
      where += (k ? ", " : "(vertex ") + std::to_string(r.unconverged[k]) + ": " + scientific(r.residualPerVertex[r.unconverged[k]]);
    if (r.unconverged.size() > 5) where += ", ...";
    if (!where.empty()) where += ")";
    c.push_back(makeCheck("convergence", "convergence", "cage vertices above the residual target", double(r.unconverged.size()), 0.0, where));
  }
  return c;
}

std::vector<BakeCheck> modelChecks(const ModelFigures& m, const BakeThresholds& th) {
  std::vector<BakeCheck> c;
  const std::size_t uncovered = m.outside + m.withoutData;
  c.push_back(makeCheck("model_coverage", "model coverage", "fraction of model points outside the cage or without bake data",
                        m.outsideFraction, th.maxOutsideFraction,
                        uncovered ? "(" + std::to_string(uncovered) + " of " + std::to_string(m.points) + " points; first: point " +
                                        std::to_string(m.firstUncovered) + ")"
                                  : ""));
  c.push_back(makeCheck("model_linear_precision", "model linear precision", "max |sum w v - x| / diagonal", m.maxLinearError,
                        th.maxLinearError, "at point " + std::to_string(m.worstLinearPoint)));
  c.push_back(makeCheck("model_min_weight", "model min weight", "min w_i", m.minWeight, th.minWeight,
                        "at point " + std::to_string(m.minWeightPoint), true));
  return c;
}

std::vector<BakeCheck> goldenChecks(const BakeGridTable& t, const GoldenFigures& g, const BakeThresholds& th) {
  std::vector<BakeCheck> c;
  c.push_back(makeCheck("golden_weight_difference", "golden weight difference", "max |w_i - golden w_i|", g.maxWeightDifference,
                        th.maxWeightDifference,
                        "at sample " + sampleText(t, g.worstSample) + " (vertex " + std::to_string(g.worstVertex) + ")"));
  c.push_back(makeCheck("golden_rms_weight_difference", "golden rms weight difference", "rms (w_i - golden w_i)",
                        g.rmsWeightDifference, th.maxRmsWeightDifference));
  c.push_back(makeCheck("golden_deformation_difference", "golden deformation difference",
                        "max |x' - golden x'| / diagonal", g.maxDeformationDifference, th.maxDeformationDifference,
                        "at sample " + sampleText(t, g.worstDeformationSample) + " (pose " + std::to_string(g.worstPose) + ")"));
  if (g.commonSamples == 0)
    c.push_back(makeCheck("golden_common_samples", "golden common samples", "common interior samples", 0.0, 1.0, "", true));
  return c;
}

}  // namespace cagebake
