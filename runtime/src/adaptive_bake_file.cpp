// Opening a version-2 (adaptive) bake: levels 1.. and the leaf masks (adaptive_bake_file.h).
#include "adaptive_bake_file.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <exception>
#include <map>

#include "cagebake/grids/error.h"

namespace cagebake::detail {
namespace {

using openvdb::Coord;
using openvdb::FloatGrid;
using openvdb::MaskGrid;
using LeafT = FloatGrid::TreeType::LeafNodeType;

[[noreturn]] void bad(const std::string& path, const std::string& message) {
  throw Error(ExitCode::DataError, path, message, "re-bake the cage");
}

std::map<std::string, std::size_t> gridsByName(const BakeFileIndex& index) {
  std::map<std::string, std::size_t> out;
  for (std::size_t g = 0; g < index.grids.size(); ++g) out.emplace(index.grids[g].name, g);  // first of a name
  return out;
}

std::size_t entryOf(const std::string& path, const std::map<std::string, std::size_t>& names, const std::string& name,
                    const std::string& what) {
  const auto it = names.find(name);
  if (it == names.end()) bad(path, fmt::format("the adaptive bake has no grid '{}' ({})", name, what));
  return it->second;
}

// Level k's transform: scale voxelSize 2^k, translation origin (to 1e-9 of a fine voxel).
void checkLevelTransform(const std::string& path, const openvdb::GridBase& grid, const BakeGridLayout& L, int k) {
  const double h = std::ldexp(L.voxelSize, k), tol = 1e-9 * L.voxelSize;
  const openvdb::math::Transform& xf = grid.transform();
  const openvdb::Vec3d o(L.origin.x, L.origin.y, L.origin.z);
  bool ok = xf.isLinear() && (xf.indexToWorld(openvdb::Vec3d(0.0)) - o).length() <= tol;
  for (int a = 0; a < 3 && ok; ++a) {
    openvdb::Vec3d e(0.0), expected = o;
    e[a] = 1.0;
    expected[a] += h;
    ok = (xf.indexToWorld(e) - expected).length() <= tol;
  }
  if (!ok)
    bad(path, fmt::format("grid '{}' has another transform than level {} of the bake (voxel size {})", grid.getName(), k, h));
}

void checkLevelTag(const std::string& path, const openvdb::GridBase& grid, int k) {
  const auto tag = grid.getMetadata<openvdb::Int64Metadata>("cagebake.level");
  if (!tag || tag->value() != k)
    bad(path, fmt::format("grid '{}' is not tagged as level {} (grid metadata cagebake.level)", grid.getName(), k));
}

std::array<std::int32_t, 3> levelDims(const BakeGridLayout& L, int k) {
  return {((L.dims[0] - 1) >> k) + 1, ((L.dims[1] - 1) >> k) + 1, ((L.dims[2] - 1) >> k) + 1};
}

bool inside(const Coord& c, const std::array<std::int32_t, 3>& d) {
  return c.x() >= 0 && c.y() >= 0 && c.z() >= 0 && c.x() < d[0] && c.y() < d[1] && c.z() < d[2];
}

template <class Grid>
void checkVoxelsInLevel(const std::string& path, const Grid& grid, const std::array<std::int32_t, 3>& dims, int k) {
  if (grid.tree().hasActiveTiles())
    bad(path, fmt::format("grid '{}' has active tiles (an adaptive bake stores voxels only)", grid.getName()));
  for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf) {
    const Coord o = leaf->origin();
    if (inside(o, dims) && inside(o + Coord(7), dims)) continue;
    for (auto it = leaf->cbeginValueOn(); it; ++it)
      if (!inside(it.getCoord(), dims))
        bad(path, fmt::format("grid '{}' has a value outside level {} (index {} {} {})", grid.getName(), k,
                              it.getCoord().x(), it.getCoord().y(), it.getCoord().z()));
  }
}

template <class F>
void forEachOn(const LeafT::NodeMaskType& mask, F&& f) {
  for (openvdb::Index w = 0; w < LeafT::NodeMaskType::WORD_COUNT; ++w)
    for (openvdb::Index64 bits = mask.template getWord<openvdb::Index64>(w); bits; bits &= bits - 1)
      f(int(w * 64 + openvdb::Index(__builtin_ctzll(bits))));
}

// One coarse level's V grids -> its table: slots in block order, rows in slot then local order.
BakeLevel buildLevel(const std::string& path, const BakeMetadata& meta, int k, const std::vector<FloatGrid::Ptr>& grids) {
  BakeLevel level;
  level.level = k;
  level.vertexCount = grids.size();
  level.dims = levelDims(meta.layout, k);
  for (int a = 0; a < 3; ++a) level.blockDims[std::size_t(a)] = (level.dims[std::size_t(a)] + 7) >> 3;
  const std::size_t blocks = std::size_t(level.blockDims[0]) * std::size_t(level.blockDims[1]) * std::size_t(level.blockDims[2]);
  const auto blockOf = [&](const Coord& o) {
    return std::size_t((o.x() >> 3) + std::int64_t(level.blockDims[0]) * ((o.y() >> 3) + std::int64_t(level.blockDims[1]) * (o.z() >> 3)));
  };
  std::vector<LeafT::NodeMaskType> masks;  // per slot, the union over the grids
  level.blockSlot.assign(blocks, -1);
  std::vector<std::uint8_t> present(blocks, 0);
  for (const auto& g : grids)
    for (auto leaf = g->tree().cbeginLeaf(); leaf; ++leaf)
      if (!leaf->isEmpty()) present[blockOf(leaf->origin())] = 1;
  std::vector<Coord> slotOrigin;
  for (std::size_t b = 0; b < blocks; ++b) {
    if (!present[b]) continue;
    level.blockSlot[b] = std::int32_t(slotOrigin.size());
    const std::int64_t bx = level.blockDims[0], by = level.blockDims[1];
    slotOrigin.emplace_back(int(std::int64_t(b) % bx * 8), int(std::int64_t(b) / bx % by * 8), int(std::int64_t(b) / (bx * by) * 8));
  }
  masks.resize(slotOrigin.size());
  for (const auto& g : grids)
    for (auto leaf = g->tree().cbeginLeaf(); leaf; ++leaf) masks[std::size_t(level.blockSlot[blockOf(leaf->origin())])] |= leaf->getValueMask();
  level.slotRow.assign(slotOrigin.size() * 512, -1);
  std::int64_t rows = 0;
  for (std::size_t slot = 0; slot < slotOrigin.size(); ++slot)
    forEachOn(masks[slot], [&](int n) { level.slotRow[slot * 512 + std::size_t(n)] = std::int32_t(rows++); });
  if (rows != meta.levelSamples[std::size_t(k)])
    bad(path, fmt::format("level {} stores {} samples, its metadata (cagebake.level_{}_samples) says {}", k, rows, k,
                          meta.levelSamples[std::size_t(k)]));
  const std::size_t V = grids.size();
  level.rowWeights.assign(std::size_t(rows) * V, 0.0f);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, V, 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v)
      for (auto leaf = grids[v]->tree().cbeginLeaf(); leaf; ++leaf) {
        const std::int32_t* slotRows = level.slotRow.data() + std::size_t(level.blockSlot[blockOf(leaf->origin())]) * 512;
        const float* data = leaf->buffer().data();
        forEachOn(leaf->getValueMask(), [&](int n) { level.rowWeights[std::size_t(slotRows[n]) * V + v] = data[n]; });
      }
  });
  return level;
}

MaskGrid::Ptr readLeafMask(const std::string& path, const BakeMetadata& meta, const BakeGridReader& reader,
                           const std::map<std::string, std::size_t>& names, int k, BakeGridReader::Scratch& scratch) {
  const std::string name = leafMaskGridName(k);
  const std::size_t entry = entryOf(path, names, name, fmt::format("the leaf cells of level {}", k));
  MaskGrid::Ptr mask = openvdb::gridPtrCast<MaskGrid>(reader.read(entry, scratch));
  if (!mask) bad(path, fmt::format("grid '{}' is not a mask grid", name));
  checkLevelTransform(path, *mask, meta.layout, k);
  checkLevelTag(path, *mask, k);
  checkGridChecksum(path, *mask);
  checkVoxelsInLevel(path, *mask, levelDims(meta.layout, k), k);
  if (std::int64_t(mask->activeVoxelCount()) != meta.levelLeaves[std::size_t(k)])
    bad(path, fmt::format("level {} has {} leaf cells, its metadata (cagebake.level_{}_leaves) says {}", k,
                          mask->activeVoxelCount(), k, meta.levelLeaves[std::size_t(k)]));
  return mask;
}

template <class RowAt>
void checkLeafCorners(const std::string& path, const MaskGrid& mask, int k, const RowAt& rowAt) {
  for (auto it = mask.tree().cbeginValueOn(); it; ++it) {
    const Coord c = it.getCoord();
    for (int corner = 0; corner < 8; ++corner)
      if (rowAt(c.x() + (corner & 1), c.y() + ((corner >> 1) & 1), c.z() + (corner >> 2)) < 0)
        bad(path, fmt::format("level {} leaf cell ({}, {}, {}) has a corner without weights (damaged or inconsistent bake)",
                              k, c.x(), c.y(), c.z()));
  }
}

}  // namespace

bool CoarseLevels::covers(const Coord& c) const {
  for (std::size_t l = 0; l < accessors.size(); ++l) {
    const int k = int(l) + 1, side = 1 << k;
    // The leaf cells whose closed box [side I, side (I + 1)] holds c: I = c >> k, and I - 1
    // too where c lies on a level-k plane.
    Coord lo(c.x() >> k, c.y() >> k, c.z() >> k);
    const Coord hi = lo;
    for (int a = 0; a < 3; ++a)
      if ((c[a] & (side - 1)) == 0) lo[a] -= 1;
    for (int z = lo.z(); z <= hi.z(); ++z)
      for (int y = lo.y(); y <= hi.y(); ++y)
        for (int x = lo.x(); x <= hi.x(); ++x)
          if (accessors[l].isValueOn(Coord(x, y, z))) return true;
  }
  return false;
}

std::vector<std::string> adaptiveGridNames(const BakeMetadata& meta) {
  std::vector<std::string> names;
  const std::size_t V = meta.cageVertices.size();
  for (int k = 0; k < meta.levels; ++k) {
    for (std::size_t v = 0; v < V; ++v) names.push_back(levelGridName(weightGridName(v, V), k));
    names.push_back(leafMaskGridName(k));
  }
  names.push_back(kSignedDistanceGridName);
  return names;
}

CoarseLevels readCoarseLevels(const std::string& path, const BakeMetadata& meta, const BakeFileIndex& index,
                              const BakeGridReader& reader) {
  CoarseLevels out;
  const auto names = gridsByName(index);
  const std::size_t V = meta.cageVertices.size();
  BakeGridReader::Scratch scratch;
  for (int k = 0; k < meta.levels; ++k) out.leafMasks.push_back(readLeafMask(path, meta, reader, names, k, scratch));
  for (int k = 1; k < meta.levels; ++k) {
    std::vector<std::size_t> entries(V);
    for (std::size_t v = 0; v < V; ++v)
      entries[v] = entryOf(path, names, levelGridName(weightGridName(v, V), k), fmt::format("cage vertex {} at level {}", v, k));
    // Read and checked in parallel; the first failure in vertex order is reported.
    std::vector<FloatGrid::Ptr> grids(V);
    std::vector<std::exception_ptr> failures(V);
    const std::array<std::int32_t, 3> dims = levelDims(meta.layout, k);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, V, 1), [&](const tbb::blocked_range<std::size_t>& r) {
      BakeGridReader::Scratch local;
      for (std::size_t v = r.begin(); v != r.end(); ++v) {
        try {
          const openvdb::GridBase::Ptr base = reader.read(entries[v], local);
          FloatGrid::Ptr g = openvdb::gridPtrCast<FloatGrid>(base);
          if (!g) bad(path, fmt::format("grid '{}' is not a float grid (it holds {})", base->getName(), base->valueType()));
          checkLevelTransform(path, *g, meta.layout, k);
          checkLevelTag(path, *g, k);
          checkGridChecksum(path, *g);
          checkVoxelsInLevel(path, *g, dims, k);
          grids[v] = g;
        } catch (...) {
          failures[v] = std::current_exception();
        }
      }
    });
    for (const auto& f : failures)
      if (f) std::rethrow_exception(f);
    for (const auto& g : grids) out.weightVoxels += g->activeVoxelCount();
    out.levels.push_back(buildLevel(path, meta, k, grids));
    BakeLevel& level = out.levels.back();
    level.leaves = meta.levelLeaves[std::size_t(k)];
    checkLeafCorners(path, *out.leafMasks[std::size_t(k)], k,
                     [&level](std::int32_t i, std::int32_t j, std::int32_t l) { return level.rowAt(i, j, l); });
  }
  for (std::size_t l = 1; l < out.leafMasks.size(); ++l) out.accessors.emplace_back(out.leafMasks[l]->getConstAccessor());
  return out;
}

void finishAdaptive(const std::string& path, const BakeMetadata& meta, CoarseLevels& coarse, BakeSamples& s,
                    BakeFileStats& stats) {
  if (std::int64_t(s.rows()) != meta.levelSamples[0])
    bad(path, fmt::format("level 0 stores {} samples, its metadata (cagebake.level_0_samples) says {}", s.rows(),
                          meta.levelSamples[0]));
  checkLeafCorners(path, *coarse.leafMasks[0], 0, [&s](std::int32_t i, std::int32_t j, std::int32_t k) { return s.rowAt(i, j, k); });
  // Fine blocks without a slot that a coarse leaf cell reaches are inside the cage.
  for (std::size_t l = 1; l < coarse.leafMasks.size(); ++l) {
    const int k = int(l);
    for (auto it = coarse.leafMasks[l]->tree().cbeginValueOn(); it; ++it) {
      const Coord c = it.getCoord();
      std::int64_t lo[3], hi[3];
      for (int a = 0; a < 3; ++a) {
        lo[a] = (std::int64_t(c[a]) << k) >> 3;
        hi[a] = std::min<std::int64_t>(((std::int64_t(c[a]) + 1) << k) >> 3, s.blockDims[std::size_t(a)] - 1);
      }
      for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
        for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
          for (std::int64_t x = lo[0]; x <= hi[0]; ++x) {
            std::int32_t& slot = s.blockSlot[std::size_t(x + s.blockDims[0] * (y + std::int64_t(s.blockDims[1]) * z))];
            if (slot == -1) slot = BakeSamples::kCoarseBlock;
          }
    }
  }
  s.coarseSdf = -s.outsideSdf;
  stats.levelSamples.assign(1, s.rows());
  stats.weightVoxels += coarse.weightVoxels;
  for (const BakeLevel& level : coarse.levels) stats.levelSamples.push_back(level.rows());
  s.coarseLevels = std::move(coarse.levels);
  coarse.accessors.clear();
}

}  // namespace cagebake::detail
