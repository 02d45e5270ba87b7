// cage.sdf: OpenVDB mesh-to-volume plus the exact classification's signs (cage_sdf.h).
#include "cagebake/bake/cage_sdf.h"

#include <openvdb/tools/MeshToVolume.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/triangle_geometry.h"

namespace cagebake {
namespace {

double distanceToCage(const Cage& cage, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  Vec3 bary;
  for (const auto& t : cage.triangles) {
    const Vec3 q = closestPointOnTriangle(p, cage.vertices[t[0]], cage.vertices[t[1]], cage.vertices[t[2]], bary);
    best = std::min(best, norm(q - p));
  }
  return best;
}

openvdb::FloatGrid::Ptr meshToLevelSet(const Cage& cage, const BakeGridLayout& layout, float exteriorVoxels,
                                       float interiorVoxels) {
  initializeOpenVdb();
  const auto xform = bakeTransform(layout);
  std::vector<openvdb::Vec3s> points(cage.vertexCount());
  for (std::size_t v = 0; v < points.size(); ++v) {
    const auto q = xform->worldToIndex(openvdb::Vec3d(cage.vertices[v].x, cage.vertices[v].y, cage.vertices[v].z));
    points[v] = openvdb::Vec3s(float(q[0]), float(q[1]), float(q[2]));
  }
  std::vector<openvdb::Vec3I> triangles(cage.triangleCount());
  for (std::size_t t = 0; t < triangles.size(); ++t)
    triangles[t] = openvdb::Vec3I(cage.triangles[t][0], cage.triangles[t][1], cage.triangles[t][2]);
  openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> mesh(points, triangles);
  auto sdf = openvdb::tools::meshToVolume<openvdb::FloatGrid>(mesh, *xform, exteriorVoxels, interiorVoxels);
  sdf->setName(kSignedDistanceGridName);
  sdf->setGridClass(openvdb::GRID_LEVEL_SET);
  return sdf;
}

// Every non-Band sample of `valued` negative (the exact distance where OpenVDB had none; a narrow
// band's inside tiles, negative, count as had).
void makeInteriorNegative(const Cage& cage, const BakeGridLayout& layout, const harmonic::ValuedSamples& valued,
                          openvdb::FloatGrid& sdf, SignFixes& fixes, bool narrowBand) {
  const SampleIndex index = layout.index();
  auto acc = sdf.getAccessor();
  for (std::size_t i = 0; i < valued.size(); ++i) {
    if (valued.kind[i] == harmonic::ValuedKind::Band) continue;
    const std::int64_t s = valued.samples[i];
    const auto ijk = index.ijk(s);
    const openvdb::Coord c{int(ijk[0]), int(ijk[1]), int(ijk[2])};
    float value;
    const bool on = acc.probeValue(c, value);
    if ((on || narrowBand) && value < 0.0f) continue;
    if (on && value > 0.0f) {
      acc.setValue(c, -value);
    } else {
      const Vec3 p = {layout.origin.x + layout.voxelSize * c.x(), layout.origin.y + layout.voxelSize * c.y(),
                      layout.origin.z + layout.voxelSize * c.z()};
      acc.setValue(c, -std::max(float(distanceToCage(cage, p)), std::numeric_limits<float>::min()));
    }
    ++fixes.madeInside;
  }
}

}  // namespace

openvdb::FloatGrid::Ptr makeCageSignedDistance(const Cage& cage, const BakeGridLayout& layout,
                                               const harmonic::ValuedSamples& valued, SignFixes& fixes,
                                               float exteriorVoxels) {
  auto sdf = meshToLevelSet(cage, layout, exteriorVoxels, std::numeric_limits<float>::max());

  const std::int64_t nx = layout.dims[0], ny = layout.dims[1], nz = layout.dims[2];
  const auto interior = [&](const openvdb::Coord& c) {
    if (c.x() < 0 || c.y() < 0 || c.z() < 0 || c.x() >= nx || c.y() >= ny || c.z() >= nz) return false;
    const std::int64_t s = c.x() + nx * (c.y() + ny * std::int64_t(c.z()));
    const auto it = std::lower_bound(valued.samples.begin(), valued.samples.end(), s);
    return it != valued.samples.end() && *it == s &&
           valued.kind[std::size_t(it - valued.samples.begin())] != harmonic::ValuedKind::Band;
  };
  // Negative where the exact classification says outside: flip.
  for (auto it = sdf->tree().beginValueOn(); it; ++it) {
    if (*it < 0.0f && !interior(it.getCoord())) {
      it.setValue(-*it);
      ++fixes.madeOutside;
    }
  }
  // Every interior sample negative.
  makeInteriorNegative(cage, layout, valued, *sdf, fixes, false);
  return sdf;
}

openvdb::FloatGrid::Ptr makeCageSignedDistanceBand(const Cage& cage, const BakeGridLayout& layout,
                                                   const harmonic::ValuedSamples& valued,
                                                   const std::function<bool(std::int64_t)>& inside, SignFixes& fixes,
                                                   float exteriorVoxels, float interiorVoxels) {
  auto sdf = meshToLevelSet(cage, layout, exteriorVoxels, interiorVoxels);
  const std::int64_t nx = layout.dims[0], ny = layout.dims[1], nz = layout.dims[2];
  for (auto it = sdf->tree().beginValueOn(); it; ++it) {
    if (!(*it < 0.0f)) continue;
    const openvdb::Coord c = it.getCoord();
    const bool in = c.x() >= 0 && c.y() >= 0 && c.z() >= 0 && c.x() < nx && c.y() < ny && c.z() < nz &&
                    inside(c.x() + nx * (c.y() + ny * std::int64_t(c.z())));
    if (!in) {
      it.setValue(-*it);
      ++fixes.madeOutside;
    }
  }
  makeInteriorNegative(cage, layout, valued, *sdf, fixes, true);
  return sdf;
}

}  // namespace cagebake
