// Loading a bake's grids into the flat BakeGridTable (bake_grid_table.h). The only verify
// translation unit with OpenVDB headers.
#include "cagebake/verify/bake_grid_table.h"

#include <openvdb/io/File.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/error.h"
#include "cagebake/runtime/harmonic_bake_file_vdb.h"

namespace cagebake {
namespace {

using openvdb::Coord;
using openvdb::FloatGrid;

[[noreturn]] void bad(const std::string& path, const std::string& message, const std::string& hint = {}) {
  throw Error(ExitCode::DataError, path, message, hint);
}

// Level `level`'s transform: the layout's scaled by 2^level, the same origin (to 1e-9 voxel).
bool sameTransform(const openvdb::math::Transform& xf, const BakeGridLayout& layout, int level = 0) {
  const double h = std::ldexp(layout.voxelSize, level), tol = 1e-9 * layout.voxelSize;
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

template <class Grid>
typename Grid::Ptr readGrid(openvdb::io::File& file, const std::string& path, const std::string& name,
                            const BakeGridLayout& layout, int level, const char* kind) {
  if (!file.hasGrid(name)) bad(path, "the bake has no grid '" + name + "'", "re-bake the cage");
  openvdb::GridBase::Ptr base = file.readGrid(name);
  typename Grid::Ptr grid = openvdb::gridPtrCast<Grid>(base);
  if (!grid) bad(path, "grid '" + name + "' is not a " + kind + " grid (it holds " + base->valueType() + ")");
  if (!sameTransform(grid->transform(), layout, level))
    bad(path, "grid '" + name + "' has another transform than " +
                  (level == 0 ? std::string("the bake layout") : "level " + std::to_string(level) + " of the bake") +
                  " (voxel size and origin)");
  checkGridChecksum(path, *grid);
  return grid;
}

FloatGrid::Ptr readFloatGrid(openvdb::io::File& file, const std::string& path, const std::string& name,
                             const BakeGridLayout& layout, int level = 0) {
  return readGrid<FloatGrid>(file, path, name, layout, level, "float");
}

std::array<std::int32_t, 3> levelDims(const BakeGridLayout& L, int k) {
  return {((L.dims[0] - 1) >> k) + 1, ((L.dims[1] - 1) >> k) + 1, ((L.dims[2] - 1) >> k) + 1};
}

bool inDims(const Coord& c, const std::array<std::int32_t, 3>& d) {
  return c.x() >= 0 && c.y() >= 0 && c.z() >= 0 && c.x() < d[0] && c.y() < d[1] && c.z() < d[2];
}

// Level k >= 1 of a version-2 bake: its V weight grids and its leaf mask into a BakeLevelTable.
// cage.sdf (level 0's transform) gives rowInside at the node's fine sample.
BakeLevelTable readCoarseLevel(openvdb::io::File& file, const std::string& path, const BakeMetadata& meta, int k,
                               const FloatGrid& sdf) {
  BakeLevelTable level;
  level.level = k;
  level.dims = levelDims(meta.layout, k);
  const std::size_t V = meta.cageVertices.size();
  level.vertexCount = V;
  std::vector<FloatGrid::Ptr> grids(V);
  for (std::size_t v = 0; v < V; ++v) {
    grids[v] = readFloatGrid(file, path, levelGridName(weightGridName(v, V), k), meta.layout, k);
    grids[v]->tree().voxelizeActiveTiles();
    for (auto leaf = grids[v]->tree().cbeginLeaf(); leaf; ++leaf)
      for (auto it = leaf->cbeginValueOn(); it; ++it) {
        const Coord c = it.getCoord();
        if (!inDims(c, level.dims))
          bad(path, "grid '" + grids[v]->getName() + "' has a value outside level " + std::to_string(k) + " (index " +
                        std::to_string(c.x()) + " " + std::to_string(c.y()) + " " + std::to_string(c.z()) + ")");
        level.nodeKeys.push_back(BakeLevelTable::key(c.x(), c.y(), c.z()));
      }
  }
  std::sort(level.nodeKeys.begin(), level.nodeKeys.end());
  level.nodeKeys.erase(std::unique(level.nodeKeys.begin(), level.nodeKeys.end()), level.nodeKeys.end());
  if (std::int64_t(level.nodeKeys.size()) != meta.levelSamples[std::size_t(k)])
    bad(path, "level " + std::to_string(k) + " stores " + std::to_string(level.nodeKeys.size()) +
                  " samples, its metadata (cagebake.level_" + std::to_string(k) + "_samples) says " +
                  std::to_string(meta.levelSamples[std::size_t(k)]));
  level.weights.assign(level.nodeKeys.size() * V, 0.0f);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, V, 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v < r.end(); ++v)
      for (auto leaf = grids[v]->tree().cbeginLeaf(); leaf; ++leaf)
        for (auto it = leaf->cbeginValueOn(); it; ++it) {
          const Coord c = it.getCoord();
          level.weights[std::size_t(level.rowAt(c.x(), c.y(), c.z())) * V + v] = *it;
        }
  });
  const FloatGrid::ConstAccessor acc = sdf.getConstAccessor();
  level.rowInside.resize(level.nodeKeys.size());
  for (std::int64_t r = 0; r < level.rows(); ++r) {
    const auto c = level.fineCoordinates(r);
    level.rowInside[std::size_t(r)] = acc.getValue(Coord(c[0], c[1], c[2])) < 0.0f ? 1 : 0;
  }
  const openvdb::MaskGrid::Ptr mask = readGrid<openvdb::MaskGrid>(file, path, leafMaskGridName(k), meta.layout, k, "mask");
  for (auto it = mask->tree().cbeginValueOn(); it; ++it) {
    if (!it.isVoxelValue()) bad(path, "grid '" + mask->getName() + "' has active tiles (an adaptive bake stores voxels only)");
    const Coord c = it.getCoord();
    for (int corner = 0; corner < 8; ++corner)
      if (level.rowAt(c.x() + (corner & 1), c.y() + ((corner >> 1) & 1), c.z() + (corner >> 2)) < 0)
        bad(path, "level " + std::to_string(k) + " leaf cell (" + std::to_string(c.x()) + ", " + std::to_string(c.y()) + ", " +
                      std::to_string(c.z()) + ") has a corner without weights (damaged or inconsistent bake)",
            "re-bake the cage");
    level.leafKeys.push_back(BakeLevelTable::key(c.x(), c.y(), c.z()));
  }
  std::sort(level.leafKeys.begin(), level.leafKeys.end());
  if (std::int64_t(level.leafKeys.size()) != meta.levelLeaves[std::size_t(k)])
    bad(path, "level " + std::to_string(k) + " has " + std::to_string(level.leafKeys.size()) +
                  " leaf cells, its metadata (cagebake.level_" + std::to_string(k) + "_leaves) says " +
                  std::to_string(meta.levelLeaves[std::size_t(k)]));
  return level;
}

bool inLayout(const Coord& c, const BakeGridLayout& l) {
  return c.x() >= 0 && c.y() >= 0 && c.z() >= 0 && c.x() < l.dims[0] && c.y() < l.dims[1] && c.z() < l.dims[2];
}

}  // namespace

std::int64_t BakeLevelTable::rowAt(std::int32_t i, std::int32_t j, std::int32_t k) const {
  if (i < 0 || j < 0 || k < 0 || i >= dims[0] || j >= dims[1] || k >= dims[2]) return -1;
  const std::uint64_t x = key(i, j, k);
  const auto it = std::lower_bound(nodeKeys.begin(), nodeKeys.end(), x);
  return it != nodeKeys.end() && *it == x ? std::int64_t(it - nodeKeys.begin()) : -1;
}

bool BakeLevelTable::isLeaf(std::int32_t i, std::int32_t j, std::int32_t k) const {
  if (i < 0 || j < 0 || k < 0 || i >= dims[0] || j >= dims[1] || k >= dims[2]) return false;
  return std::binary_search(leafKeys.begin(), leafKeys.end(), key(i, j, k));
}

bool startsWithOpenVdbMagic(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::int32_t magic = 0;
  in.read(reinterpret_cast<char*>(&magic), sizeof magic);
  return in.gcount() == sizeof magic && magic == openvdb::OPENVDB_MAGIC;
}

BakeMetadata loadBakeMetadata(const std::string& path) { return readBakeMetadata(path); }

BakeGridTable loadBakeGrids(const std::string& path, const BakeGridLoadOptions& options) {
  BakeGridTable t;
  t.path = path;
  initializeOpenVdb();
  t.metadata = readBakeMetadata(path);  // NoInput / DataError, fingerprint checked
  const bool adaptive = t.metadata.formatVersion == kBakeFormatVersionAdaptive;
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
      const std::string name = adaptive ? levelGridName(weightGridName(v, V), 0) : weightGridName(v, V);
      grids[v] = readFloatGrid(file, path, name, L);
      grids[v]->tree().voxelizeActiveTiles();
    }
    sdf = readFloatGrid(file, path, kSignedDistanceGridName, L);
    if (adaptive)
      for (int k = 1; k < t.metadata.levels; ++k) t.coarse.push_back(readCoarseLevel(file, path, t.metadata, k, *sdf));
    file.close();
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throwReadFailure(path, "cannot read the bake's grids", e);
  }

  // 1. Interior samples (cage.sdf < 0, tiles included) and valued samples (any weight stored);
  // version 2: the fine samples in or on a coarse leaf cell (the coarse level holds them).
  enum : std::uint8_t { kInside = 1, kValued = 2, kCovered = 4 };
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

  for (const BakeLevelTable& level : t.coarse)
    for (const std::uint64_t leaf : level.leafKeys) {
      const auto c = BakeLevelTable::unpack(leaf);
      std::int32_t lo[3], hi[3];
      for (int a = 0; a < 3; ++a) {
        lo[a] = c[std::size_t(a)] << level.level;
        hi[a] = std::min((c[std::size_t(a)] + 1) << level.level, L.dims[std::size_t(a)] - 1);
      }
      for (std::int32_t k = lo[2]; k <= hi[2]; ++k)
        for (std::int32_t j = lo[1]; j <= hi[1]; ++j)
          for (std::int32_t i = lo[0]; i <= hi[0]; ++i) mask[std::size_t(t.flatIndex(i, j, k))] |= kCovered;
    }

  // 2. Rows in sample order: valued samples, and interior ones no coarse level covers.
  const auto hasRow = [](std::uint8_t m) { return (m & kValued) || m == kInside; };
  t.rowOfSample.assign(samples, -1);
  std::size_t rows = 0;
  for (std::size_t s = 0; s < samples; ++s) {
    rows += hasRow(mask[s]);
    t.coveredSamples += mask[s] == (kInside | kCovered);
  }
  if (rows > std::size_t(std::numeric_limits<std::int32_t>::max())) bad(path, "the bake has too many samples to verify");
  t.rowSample.reserve(rows);
  t.rowInside.reserve(rows);
  const bool gridSamples = options.gridSamples && t.metadata.tableVersion > 0 && !adaptive;
  std::vector<std::uint8_t> rowValued;  // for gridSamples: the rows a weight grid stores
  if (gridSamples) rowValued.reserve(rows);
  for (std::size_t s = 0; s < samples; ++s) {
    if (!hasRow(mask[s])) continue;
    t.rowOfSample[s] = std::int32_t(t.rowSample.size());
    t.rowSample.push_back(std::int64_t(s));
    t.rowInside.push_back(mask[s] & kInside ? 1 : 0);
    if (gridSamples) rowValued.push_back(mask[s] & kValued ? 1 : 0);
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
  if (gridSamples) {
    grids.clear();  // the weights are in t.weights now; cage.sdf is still needed
    BakeSampleRows in;
    in.rows = t.rowSample.size();
    in.vertexCount = V;
    in.sample = t.rowSample.data();
    in.weights = t.weights.data();
    in.valued = rowValued.data();
    t.gridSamples = std::make_shared<const BakeSamples>(bakeSamplesOfRows(path, t.metadata, in, *sdf));
  }
  return t;
}

}  // namespace cagebake
