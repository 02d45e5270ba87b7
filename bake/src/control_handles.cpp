// Interior control handles (control_handles.h, docs/handles.md).
#include "cagebake/bake/control_handles.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cagebake/bake/mean_value.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/triangle_geometry.h"
#include "sparse_handles.h"

namespace cagebake {
namespace {

[[noreturn]] void bad(const std::string& path, const std::string& what, const std::string& hint = {}) {
  throw Error(ExitCode::DataError, path, what, hint);
}

std::string text(const Vec3& p) {
  std::ostringstream os;
  os.precision(6);
  os << "(" << p.x << ", " << p.y << ", " << p.z << ")";
  return os.str();
}

Vec3 readPoint(const nlohmann::json& j, const std::string& path, const std::string& where) {
  if (!j.is_array() || j.size() != 3) bad(path, where + " is not a point [x, y, z]");
  Vec3 p;
  double* c[3] = {&p.x, &p.y, &p.z};
  for (std::size_t k = 0; k < 3; ++k) {
    if (!j[k].is_number()) bad(path, where + " has a coordinate that is not a number");
    *c[k] = j[k].get<double>();
    if (!std::isfinite(*c[k])) bad(path, where + " has a non-finite coordinate");
  }
  return p;
}

// One segment of a handle (a point is a segment with a == b), in control-vertex terms.
struct Segment {
  std::uint32_t ia, ib;  // handle vertex indices
  std::string name;      // "point 2", "polyline 0 segment 3"
};

std::vector<Segment> segmentsOf(const ControlHandles& h) {
  std::vector<Segment> out;
  for (std::size_t k = 0; k < h.points.size(); ++k) out.push_back({h.points[k], h.points[k], "point " + std::to_string(k)});
  for (std::size_t l = 0; l < h.polylines.size(); ++l)
    for (std::size_t k = 0; k + 1 < h.polylines[l].size(); ++k)
      out.push_back({h.polylines[l][k], h.polylines[l][k + 1], "polyline " + std::to_string(l) + " segment " + std::to_string(k)});
  return out;
}

// Moeller-Trumbore: does the closed segment [a, b] meet triangle (p, q, r)?
bool segmentHitsTriangle(const Vec3& a, const Vec3& b, const Vec3& p, const Vec3& q, const Vec3& r) {
  const Vec3 d = b - a, e1 = q - p, e2 = r - p;
  const Vec3 s1 = cross(d, e2);
  const double det0 = dot(s1, e1);
  if (std::fabs(det0) < 1e-300) return false;  // parallel: the distance check catches a touch
  const double inv = 1.0 / det0;
  const Vec3 o = a - p;
  const double u = dot(o, s1) * inv;
  if (u < 0.0 || u > 1.0) return false;
  const Vec3 s2 = cross(o, e1);
  const double v = dot(d, s2) * inv;
  if (v < 0.0 || u + v > 1.0) return false;
  const double t = dot(e2, s2) * inv;
  return t >= 0.0 && t <= 1.0;
}

double distanceToCage(const Cage& cage, const Vec3& x) {
  double best = INFINITY;
  Vec3 bary;
  for (const Triangle& t : cage.triangles) {
    const Vec3 c = closestPointOnTriangle(x, cage.vertices[t[0]], cage.vertices[t[1]], cage.vertices[t[2]], bary);
    best = std::min(best, squaredNorm(c - x));
  }
  return std::sqrt(best);
}

// Infinity-norm distance from s to segment [a, b] at most `r` (slab test against the cube).
bool segmentMeetsCube(const Vec3& a, const Vec3& b, const Vec3& s, double r) {
  double t0 = 0.0, t1 = 1.0;
  const double av[3] = {a.x, a.y, a.z}, dv[3] = {b.x - a.x, b.y - a.y, b.z - a.z}, sv[3] = {s.x, s.y, s.z};
  for (int k = 0; k < 3; ++k) {
    const double lo = sv[k] - r, hi = sv[k] + r;
    if (dv[k] == 0.0) {
      if (av[k] < lo || av[k] > hi) return false;
      continue;
    }
    double u0 = (lo - av[k]) / dv[k], u1 = (hi - av[k]) / dv[k];
    if (u0 > u1) std::swap(u0, u1);
    t0 = std::max(t0, u0);
    t1 = std::min(t1, u1);
    if (t0 > t1) return false;
  }
  return true;
}

// Parameter of the point of [a, b] nearest x.
double nearestParameter(const Vec3& a, const Vec3& b, const Vec3& x) {
  const double l2 = squaredNorm(b - a);
  return l2 > 0.0 ? std::clamp(dot(x - a, b - a) / l2, 0.0, 1.0) : 0.0;
}

}  // namespace

ControlHandles loadControlHandles(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ExitCode::NoInput, path, "cannot read the handle file");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception&) {
    bad(path, "not a handle file (JSON {\"points\": [[x, y, z], ...], \"polylines\": [[[x, y, z], ...], ...]})");
  }
  if (!j.is_object()) bad(path, "not a handle file: the JSON is not an object");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "points" && it.key() != "polylines") bad(path, "unknown key \"" + it.key() + "\" (points, polylines)");
  ControlHandles h;
  if (j.contains("points")) {
    if (!j["points"].is_array()) bad(path, "\"points\" is not an array of points");
    for (std::size_t k = 0; k < j["points"].size(); ++k) {
      h.points.push_back(std::uint32_t(h.vertices.size()));
      h.vertices.push_back(readPoint(j["points"][k], path, "point " + std::to_string(k)));
    }
  }
  if (j.contains("polylines")) {
    if (!j["polylines"].is_array()) bad(path, "\"polylines\" is not an array of polylines");
    for (std::size_t l = 0; l < j["polylines"].size(); ++l) {
      const auto& pl = j["polylines"][l];
      const std::string name = "polyline " + std::to_string(l);
      if (!pl.is_array() || pl.size() < 2) bad(path, name + " needs at least 2 vertices");
      std::vector<std::uint32_t> line;
      for (std::size_t k = 0; k < pl.size(); ++k) {
        const Vec3 p = readPoint(pl[k], path, name + " vertex " + std::to_string(k));
        if (k > 0 && p == h.vertices.back()) bad(path, name + " repeats vertex " + std::to_string(k - 1) + " (a zero-length segment)");
        line.push_back(std::uint32_t(h.vertices.size()));
        h.vertices.push_back(p);
      }
      h.polylines.push_back(std::move(line));
    }
  }
  if (h.vertices.empty()) bad(path, "the handle file holds no handle vertex");
  return h;
}

std::string encodeControlHandles(const ControlHandles& h, double minValue) {
  nlohmann::ordered_json j;
  const auto v = std::uint64_t(h.cageVertexCount);
  j["cage_vertex_count"] = v;
  nlohmann::ordered_json points = nlohmann::ordered_json::array(), lines = nlohmann::ordered_json::array();
  for (std::uint32_t p : h.points) points.push_back(v + p);
  for (const auto& l : h.polylines) {
    nlohmann::ordered_json line = nlohmann::ordered_json::array();
    for (std::uint32_t p : l) line.push_back(v + p);
    lines.push_back(std::move(line));
  }
  j["points"] = std::move(points);
  j["polylines"] = std::move(lines);
  j["min_value"] = minValue;
  return j.dump();
}

std::string controlHandlesIdentity(const ControlHandles& h) {
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(encodeControlHandles(h, 0.0));
  j.erase("min_value");
  return j.dump();
}

ControlHandles decodeControlHandles(const std::string& json, const std::vector<Vec3>& controlVertices, const std::string& path) {
  ControlHandles h;
  try {
    const nlohmann::json j = nlohmann::json::parse(json);
    h.cageVertexCount = j.at("cage_vertex_count").get<std::size_t>();
    if (h.cageVertexCount > controlVertices.size()) bad(path, "cagebake.handles: more cage vertices than the bake's cage");
    const std::size_t count = controlVertices.size() - h.cageVertexCount;
    h.vertices.assign(controlVertices.begin() + std::ptrdiff_t(h.cageVertexCount), controlVertices.end());
    std::vector<char> used(count, 0);
    auto index = [&](const nlohmann::json& x) {
      const std::size_t i = x.get<std::size_t>();
      if (i < h.cageVertexCount || i >= controlVertices.size() || used[i - h.cageVertexCount])
        bad(path, "cagebake.handles names a control vertex that is not a handle vertex, or twice");
      used[i - h.cageVertexCount] = 1;
      return std::uint32_t(i - h.cageVertexCount);
    };
    for (const auto& p : j.at("points")) h.points.push_back(index(p));
    for (const auto& l : j.at("polylines")) {
      std::vector<std::uint32_t> line;
      for (const auto& p : l) line.push_back(index(p));
      if (line.size() < 2) bad(path, "cagebake.handles has a polyline of fewer than 2 vertices");
      h.polylines.push_back(std::move(line));
    }
    if (std::count(used.begin(), used.end(), 0) != 0) bad(path, "cagebake.handles leaves a handle vertex out");
    h.minValue = j.at("min_value").get<double>();
  } catch (const nlohmann::json::exception&) {
    bad(path, "cagebake.handles is not valid handle metadata");
  }
  return h;
}

void checkControlHandles(const Cage& cage, const ControlHandles& h, double voxelSize, const std::string& path,
                         double minVoxels) {
  const std::vector<Segment> segments = segmentsOf(h);
  // Crossing first (its message is the most useful), then inside, then the distance.
  for (const Segment& s : segments) {
    if (s.ia == s.ib) continue;
    for (std::size_t t = 0; t < cage.triangles.size(); ++t) {
      const Triangle& tr = cage.triangles[t];
      if (segmentHitsTriangle(h.vertices[s.ia], h.vertices[s.ib], cage.vertices[tr[0]], cage.vertices[tr[1]],
                              cage.vertices[tr[2]]))
        bad(path, "handle " + s.name + " crosses the cage (triangle " + std::to_string(t) + ")",
            "handles must lie inside the cage");
    }
  }
  std::vector<std::array<double, 4>> scratch;
  for (const Segment& s : segments)
    if (windingNumber(cage.vertices, cage.triangles, h.vertices[s.ia], scratch) < 0.5)
      bad(path, "handle " + s.name + " lies outside the cage (vertex at " + text(h.vertices[s.ia]) + ")",
          "handles must lie inside the cage");
  const double need = minVoxels * voxelSize;
  for (const Segment& s : segments) {
    const Vec3 a = h.vertices[s.ia], b = h.vertices[s.ib];
    const int steps = std::max(1, int(std::ceil(norm(b - a) / (voxelSize / 8.0))));
    for (int k = 0; k <= steps; ++k) {
      const Vec3 x = a + (double(k) / steps) * (b - a);
      const double d = distanceToCage(cage, x);
      if (d < need) {
        std::ostringstream os;
        os.precision(3);
        os << "handle " << s.name << " comes within " << d / voxelSize << " voxels of the cage at " << text(x)
           << " (at least " << minVoxels << " voxels of " << voxelSize << " needed at this resolution)";
        bad(path, os.str(), "move the handle inward or raise the resolution");
      }
    }
  }
}

Cage makeControlCage(const Cage& cage, ControlHandles& h) {
  TriangleMesh mesh{cage.vertices, cage.triangles};
  mesh.points.insert(mesh.points.end(), h.vertices.begin(), h.vertices.end());
  h.cageVertexCount = cage.vertexCount();
  return makeCage(std::move(mesh), "control cage");
}

namespace detail {

// The handle samples of `domain` and their value rows (docs/handles.md "Samples"), for the
// uniform and the sparse voxelisation alike: isUnknown(flat) says whether a sample is an
// interior unknown; mark(flat, row) makes it Dirichlet with that boundary-value row.
std::int64_t addHandleSamplesWith(const Cage& control, const ControlHandles& h, const BakeDomain& domain,
                                  harmonic::BoundaryValues& boundaryValues, const std::string& path, double& minValue,
                                  const std::function<bool(std::int64_t)>& isUnknown,
                                  const std::function<void(std::int64_t, std::int32_t)>& mark) {
  minValue = 0.0;
  const std::vector<Segment> segments = segmentsOf(h);
  // Every sample within 1 voxel (infinity norm) of a handle, with its nearest segment and the
  // parameter there; the nearest over all handles (ties: the first segment), deterministic.
  struct Nearest {
    double distance2;
    std::size_t segment;
    double t;
  };
  std::map<std::int64_t, Nearest> samples;
  for (std::size_t si = 0; si < segments.size(); ++si) {
    const Vec3 a = domain.toIndex(h.vertices[segments[si].ia]), b = domain.toIndex(h.vertices[segments[si].ib]);
    std::int32_t lo[3], hi[3];
    const double av[3] = {a.x, a.y, a.z}, bv[3] = {b.x, b.y, b.z};
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::max(0, int(std::floor(std::min(av[k], bv[k]))) - 1);
      hi[k] = std::min(domain.dims[std::size_t(k)] - 1, int(std::ceil(std::max(av[k], bv[k]))) + 1);
    }
    for (std::int32_t z = lo[2]; z <= hi[2]; ++z)
      for (std::int32_t y = lo[1]; y <= hi[1]; ++y)
        for (std::int32_t x = lo[0]; x <= hi[0]; ++x) {
          const Vec3 s(x, y, z);
          if (!segmentMeetsCube(a, b, s, 1.0 + 1e-9)) continue;
          const double t = nearestParameter(a, b, s);
          const double d2 = squaredNorm(a + t * (b - a) - s);
          const std::int64_t flat = domain.flatIndex(x, y, z);
          auto it = samples.find(flat);
          if (it == samples.end()) samples.emplace(flat, Nearest{d2, si, t});
          else if (d2 < it->second.distance2) it->second = {d2, si, t};
        }
  }
  // Value rows: hat weights at the nearest point p, plus MVC(s) - MVC(p) over the cage.
  const MeanValueCoordinates mvc(control);
  MeanValueCoordinates::Workspace ws(control);
  const std::size_t nv = control.vertexCount();
  std::vector<double> ls(nv), lp(nv);
  std::vector<std::int32_t> cols;
  std::vector<double> vals;
  for (const auto& [flat, n] : samples) {
    std::int32_t i, j, k;
    domain.coordinates(flat, i, j, k);
    const Vec3 s = domain.toWorld(Vec3(i, j, k));
    if (!isUnknown(flat))
      bad(path, "handle " + segments[n.segment].name + " is too close to the cage: its grid sample " + text(s) +
                    " is not inside",
          "move the handle inward or raise the resolution");
    const Segment& seg = segments[n.segment];
    const Vec3 a = h.vertices[seg.ia], b = h.vertices[seg.ib];
    const Vec3 p = a + n.t * (b - a);
    mvc.evaluate(s, ls.data(), ws);
    mvc.evaluate(p, lp.data(), ws);
    cols.clear();
    vals.clear();
    for (std::size_t c = 0; c < h.cageVertexCount; ++c) {
      const double d = ls[c] - lp[c];
      if (d != 0.0) {
        cols.push_back(std::int32_t(c));
        vals.push_back(d);
      }
    }
    const std::int32_t ca = std::int32_t(h.cageVertexCount + seg.ia), cb = std::int32_t(h.cageVertexCount + seg.ib);
    if (ca == cb || n.t == 0.0) {
      cols.push_back(ca);
      vals.push_back(1.0);
    } else if (n.t == 1.0) {
      cols.push_back(cb);
      vals.push_back(1.0);
    } else {
      cols.push_back(ca);
      vals.push_back(1.0 - n.t);
      cols.push_back(cb);
      vals.push_back(n.t);
    }
    for (double x : vals) minValue = std::min(minValue, x);
    mark(flat, boundaryValues.addRow(cols.data(), vals.data(), int(cols.size())));
  }
  return std::int64_t(samples.size());
}

}  // namespace detail

std::int64_t addHandleSamples(const Cage& control, const ControlHandles& h, CageVoxelization& vox, const std::string& path,
                              double& minValue) {
  auto& classes = vox.system.classes;
  return detail::addHandleSamplesWith(
      control, h, vox.domain, vox.boundaryValues, path, minValue,
      [&](std::int64_t flat) { return classes[std::size_t(flat)] == harmonic::SampleClass::Unknown; },
      [&](std::int64_t flat, std::int32_t row) {
        classes[std::size_t(flat)] = harmonic::SampleClass::Dirichlet;
        vox.system.dirichlet.push_back({flat, row});
      });
}

std::int64_t addHandleSamplesSparse(const Cage& control, const ControlHandles& h, SparseCageVoxelization& vox,
                                    const std::string& path, double& minValue) {
  const BakeDomain& d = vox.domain;
  const auto coordinates = [&](std::int64_t flat, std::int64_t c[3]) {
    c[0] = flat % d.dims[0];
    c[1] = (flat / d.dims[0]) % d.dims[1];
    c[2] = flat / (std::int64_t(d.dims[0]) * d.dims[1]);
  };
  std::vector<harmonic::DirichletSample> added;
  const std::int64_t n = detail::addHandleSamplesWith(
      control, h, d, vox.boundaryValues, path, minValue,
      [&](std::int64_t flat) {
        std::int64_t c[3];
        coordinates(flat, c);
        return vox.classes.at(c[0], c[1], c[2]) == harmonic::SampleClass::Unknown;
      },
      [&](std::int64_t flat, std::int32_t row) {
        std::int64_t c[3];
        coordinates(flat, c);
        vox.classes.set(c[0], c[1], c[2], harmonic::SampleClass::Dirichlet);
        added.push_back({flat, row});
      });
  vox.dirichlet.insert(vox.dirichlet.end(), added.begin(), added.end());
  std::sort(vox.dirichlet.begin(), vox.dirichlet.end(),
            [](const harmonic::DirichletSample& a, const harmonic::DirichletSample& b) { return a.sample < b.sample; });
  return n;
}

ControlCage loadControlCage(const Cage& cage, const std::string& handlesPath, int resolution) {
  ControlCage c;
  c.handles = loadControlHandles(handlesPath);
  checkControlHandles(cage, c.handles, makeBakeDomain(cage, resolution).voxelSize, handlesPath);
  c.control = makeControlCage(cage, c.handles);
  return c;
}

}  // namespace cagebake
