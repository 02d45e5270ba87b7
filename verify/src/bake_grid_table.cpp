// Loading a bake's grids into the flat BakeGridTable (bake_grid_table.h). The only verify
// translation unit with OpenVDB headers.
#include "cagebake/verify/bake_grid_table.h"

#include <openvdb/io/File.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/error.h"

namespace cagebake {
namespace {

using openvdb::Coord;
using openvdb::FloatGrid;

[[noreturn]] void bad(const std::string& path, const std::string& message, const std::string& hint = {}) {
  throw Error(ExitCode::DataError, path, message, hint);
}

bool sameTransform(const openvdb::math::Transform& xf, const BakeGridLayout& layout) {
  const double h = layout.voxelSize, tol = 1e-9 * h;
  const openvdb::Vec3d o(layout.origin.x, layout.origin.y, layout.origin.z);
  if (!xf.isLinear() || (xf.indexToWorld(openvdb::Vec3d(0.0)) - o).length() > tol) return false;
  for (int a = 0; a < 3; ++a) {
    openvdb::Vec3d e(0.0), expected = o;
    e[a] = 1.0;
    expected[a] += h;
    if ((xf.indexToWorld(e) - expected).length() > tol) return false;
  }
  return true;
}

FloatGrid::Ptr readFloatGrid(openvdb::io::File& file, const std::string& path, const std::string& name,
                             const BakeGridLayout& layout) {
  if (!file.hasGrid(name)) bad(path, "the bake has no grid '" + name + "'", "re-bake the cage");
  openvdb::GridBase::Ptr base = file.readGrid(name);
  FloatGrid::Ptr grid = openvdb::gridPtrCast<FloatGrid>(base);
  if (!grid) bad(path, "grid '" + name + "' is not a float grid (it holds " + base->valueType() + ")");
  if (!sameTransform(grid->transform(), layout))
    bad(path, "grid '" + name + "' has another transform than the bake layout (voxel size and origin)");
  checkGridChecksum(path, *grid);
  return grid;
}

bool inLayout(const Coord& c, const BakeGridLayout& l) {
  return c.x() >= 0 && c.y() >= 0 && c.z() >= 0 && c.x() < l.dims[0] && c.y() < l.dims[1] && c.z() < l.dims[2];
}

}  // namespace

bool startsWithOpenVdbMagic(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::int32_t magic = 0;
  in.read(reinterpret_cast<char*>(&magic), sizeof magic);
  return in.gcount() == sizeof magic && magic == openvdb::OPENVDB_MAGIC;
}

BakeMetadata loadBakeMetadata(const std::string& path) { return readBakeMetadata(path); }

BakeGridTable loadBakeGrids(const std::string& path) {
  BakeGridTable t;
  t.path = path;
  initializeOpenVdb();
  t.metadata = readBakeMetadata(path);  // NoInput / DataError, fingerprint checked
  if (t.metadata.formatVersion == kBakeFormatVersionAdaptive)  // TODO(issue 15): verify every level
    bad(path, "an adaptive bake (format version 2): verify checks version-1 bakes only so far");
  const BakeGridLayout& L = t.metadata.layout;
  const std::size_t V = t.metadata.cageVertices.size();
  t.vertexCount = V;
  const std::size_t samples = std::size_t(L.dims[0]) * std::size_t(L.dims[1]) * std::size_t(L.dims[2]);

  std::vector<FloatGrid::Ptr> grids(V);
  FloatGrid::Ptr sdf;
  try {
    openvdb::io::File file(path);
    file.setCopyMaxBytes(0);
    file.open(false);  // read everything now: sampling below is parallel
    for (std::size_t v = 0; v < V; ++v) {
      grids[v] = readFloatGrid(file, path, weightGridName(v, V), L);
      grids[v]->tree().voxelizeActiveTiles();
    }
    sdf = readFloatGrid(file, path, kSignedDistanceGridName, L);
    file.close();
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throwReadFailure(path, "cannot read the bake's grids", e);
  }

  // 1. Interior samples (cage.sdf < 0, tiles included) and valued samples (any weight stored).
  enum : std::uint8_t { kInside = 1, kValued = 2 };
  std::vector<std::uint8_t> mask(samples, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, L.dims[2]), [&](const tbb::blocked_range<int>& r) {
    FloatGrid::ConstAccessor acc = sdf->getConstAccessor();
    for (int k = r.begin(); k < r.end(); ++k)
      for (int j = 0; j < L.dims[1]; ++j)
        for (int i = 0; i < L.dims[0]; ++i)
          if (acc.getValue(Coord(i, j, k)) < 0.0f) mask[std::size_t(t.flatIndex(i, j, k))] = kInside;
  });
  t.activeVoxels.assign(V, 0);
  for (std::size_t v = 0; v < V; ++v)
    for (auto leaf = grids[v]->tree().cbeginLeaf(); leaf; ++leaf)
      for (auto it = leaf->cbeginValueOn(); it; ++it) {
        const Coord c = it.getCoord();
        if (!inLayout(c, L))
          bad(path, "grid '" + grids[v]->getName() + "' has a value outside the bake's samples (index " +
                        std::to_string(c.x()) + " " + std::to_string(c.y()) + " " + std::to_string(c.z()) + ")");
        mask[std::size_t(t.flatIndex(c.x(), c.y(), c.z()))] |= kValued;
        ++t.activeVoxels[v];
      }

  // 2. Rows in sample order.
  t.rowOfSample.assign(samples, -1);
  std::size_t rows = 0;
  for (std::size_t s = 0; s < samples; ++s) rows += mask[s] != 0;
  if (rows > std::size_t(std::numeric_limits<std::int32_t>::max())) bad(path, "the bake has too many samples to verify");
  t.rowSample.reserve(rows);
  t.rowInside.reserve(rows);
  for (std::size_t s = 0; s < samples; ++s) {
    if (!mask[s]) continue;
    t.rowOfSample[s] = std::int32_t(t.rowSample.size());
    t.rowSample.push_back(std::int64_t(s));
    t.rowInside.push_back(mask[s] & kInside ? 1 : 0);
    if (mask[s] & kInside) ++t.insideSamples;
    if (mask[s] == kInside) ++t.insideWithoutWeights;
  }
  mask.clear();
  mask.shrink_to_fit();

  // 3. The weights, one grid (column) per task.
  t.weights.assign(rows * V, 0.0f);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, V, 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v < r.end(); ++v)
      for (auto leaf = grids[v]->tree().cbeginLeaf(); leaf; ++leaf)
        for (auto it = leaf->cbeginValueOn(); it; ++it) {
          const Coord c = it.getCoord();
          const std::int32_t row = t.rowOfSample[std::size_t(t.flatIndex(c.x(), c.y(), c.z()))];
          t.weights[std::size_t(row) * V + v] = *it;
        }
  });
  return t;
}

}  // namespace cagebake
