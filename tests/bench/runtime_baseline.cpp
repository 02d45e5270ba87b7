// Naive baselines for the runtime benchmark (runtime_baseline.h). The benchmark's only
// OpenVDB translation unit.
#include "runtime_baseline.h"

#include <tbb/blocked_range.h>
#include <openvdb/io/File.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/runtime/harmonic_bake_file_vdb.h"

namespace cagebake::bench {

NaiveWeights naiveBind(const HarmonicBakeFile& bake, const std::vector<Vec3>& points, int maxInfluences) {
  const auto& grids = bakeWeightGrids(bake);
  const BakeGridLayout& L = bake.layout();
  NaiveWeights out(points.size());
  for (std::size_t p = 0; p < points.size(); ++p) {
    const Vec3 u = (1.0 / L.voxelSize) * (points[p] - L.origin);
    const double bx = std::floor(u.x), by = std::floor(u.y), bz = std::floor(u.z);
    const double fx = u.x - bx, fy = u.y - by, fz = u.z - bz;
    std::map<std::uint32_t, double> w;
    double sum = 0.0;
    for (std::size_t g = 0; g < grids.size(); ++g) {
      double value = 0.0;
      for (int c = 0; c < 8; ++c) {
        const double t = ((c & 1) ? fx : 1 - fx) * ((c & 2) ? fy : 1 - fy) * ((c & 4) ? fz : 1 - fz);
        const openvdb::Coord ijk(int(bx) + (c & 1), int(by) + ((c >> 1) & 1), int(bz) + (c >> 2));
        value += t * grids[g]->tree().getValue(ijk);
      }
      if (value != 0.0) {
        w[std::uint32_t(g)] = value;
        sum += value;
      }
    }
    if (maxInfluences > 0 && w.size() > std::size_t(maxInfluences)) {
      std::vector<std::pair<double, std::uint32_t>> order;
      for (const auto& [g, v] : w) order.push_back({-std::fabs(v), g});
      std::sort(order.begin(), order.end());
      std::map<std::uint32_t, double> kept;
      sum = 0.0;
      for (int k = 0; k < maxInfluences; ++k) {
        kept[order[std::size_t(k)].second] = w[order[std::size_t(k)].second];
        sum += w[order[std::size_t(k)].second];
      }
      w.swap(kept);
    }
    for (auto& [g, v] : w) v /= sum;
    out[p] = std::move(w);
  }
  return out;
}

void naiveDeform(const NaiveWeights& w, const std::vector<Vec3>& rest, const std::vector<Vec3>& restCage,
                 const std::vector<Vec3>& posed, std::vector<Vec3>& out) {
  out.resize(rest.size());
  for (std::size_t p = 0; p < rest.size(); ++p) {
    Vec3 x = rest[p];
    for (const auto& [i, v] : w[p]) x += v * (posed[i] - restCage[i]);
    out[p] = x;
  }
}

void accessorSample(const HarmonicBakeFile& bake, const std::vector<Vec3>& points, std::vector<double>& dense) {
  const auto& grids = bakeWeightGrids(bake);
  const BakeGridLayout& L = bake.layout();
  const std::size_t V = grids.size();
  dense.assign(points.size() * V, 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 256), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<openvdb::FloatGrid::ConstAccessor> acc;
    acc.reserve(V);
    for (const auto& g : grids) acc.push_back(g->getConstAccessor());
    for (std::size_t p = r.begin(); p != r.end(); ++p) {
      const Vec3 u = (1.0 / L.voxelSize) * (points[p] - L.origin);
      const double bx = std::floor(u.x), by = std::floor(u.y), bz = std::floor(u.z);
      const double fx = u.x - bx, fy = u.y - by, fz = u.z - bz;
      double t[8];
      openvdb::Coord ijk[8];
      for (int c = 0; c < 8; ++c) {
        t[c] = ((c & 1) ? fx : 1 - fx) * ((c & 2) ? fy : 1 - fy) * ((c & 4) ? fz : 1 - fz);
        ijk[c] = openvdb::Coord(int(bx) + (c & 1), int(by) + ((c >> 1) & 1), int(bz) + (c >> 2));
      }
      double* row = dense.data() + p * V;
      for (std::size_t g = 0; g < V; ++g) {
        double value = 0.0;
        for (int c = 0; c < 8; ++c) value += t[c] * acc[g].getValue(ijk[c]);
        row[g] = value;
      }
    }
  });
}

}  // namespace cagebake::bench

namespace cagebake::bench {

std::size_t ioFileReadGrids(const std::string& path) {
  initializeOpenVdb();
  const BakeMetadata meta = readBakeMetadata(path);
  const std::size_t V = meta.cageVertices.size();
  std::vector<openvdb::FloatGrid::Ptr> grids(V + 1);
  {
    openvdb::io::File file(path);
    file.setCopyMaxBytes(0);
    file.open(false);
    grids[V] = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid(kSignedDistanceGridName));
    checkGridChecksum(path, *grids[V]);
  }
  const std::size_t readers = std::max<std::size_t>(
      1, std::min<std::size_t>(4, std::min<std::size_t>(V, std::size_t(tbb::this_task_arena::max_concurrency()))));
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, readers, 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t reader = r.begin(); reader != r.end(); ++reader) {
      openvdb::io::File part(path);
      part.setCopyMaxBytes(0);
      part.open(false);
      for (std::size_t v = reader * V / readers; v < (reader + 1) * V / readers; ++v) {
        grids[v] = openvdb::gridPtrCast<openvdb::FloatGrid>(part.readGrid(weightGridName(v, V)));
        checkGridChecksum(path, *grids[v]);
      }
    }
  });
  std::size_t voxels = 0;
  for (const auto& g : grids) voxels += g->activeVoxelCount();
  return voxels;
}

}  // namespace cagebake::bench
