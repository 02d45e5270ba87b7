// Version-2 (adaptive) bake files: building and writing the per-level grids
// (adaptive_bake_file_vdb.h).
#include "cagebake/grids/adaptive_bake_file_vdb.h"

#include <fmt/format.h>

#include <cmath>

#include "cagebake/grids/error.h"

namespace cagebake {
namespace {

[[noreturn]] void internal(const std::string& name, const std::string& message) {
  throw Error(ExitCode::Internal, name, "internal error: adaptive bake: " + message);
}

openvdb::Coord coord(const std::array<std::int32_t, 3>& c) { return openvdb::Coord(c[0], c[1], c[2]); }

void tagLevel(openvdb::GridBase& grid, int level) {
  grid.insertMeta("cagebake.level", openvdb::Int64Metadata(level));
  grid.insertMeta("MultiResGrid_Level", openvdb::Int64Metadata(level));  // tools::MultiResGrid's key
}

// The stored nodes of one level as a mask, checked: in the layout, no duplicates.
openvdb::MaskGrid::Ptr nodeMask(const std::string& name, const BakeGridLayout& L, int k, const AdaptiveBakeLevel& level) {
  auto mask = openvdb::MaskGrid::create(false);
  auto acc = mask->getAccessor();
  for (const auto& n : level.nodes) {
    for (int a = 0; a < 3; ++a)
      if (n[std::size_t(a)] < 0 || (std::int64_t(n[std::size_t(a)]) << k) > std::int64_t(L.dims[std::size_t(a)]) - 1)
        internal(name, fmt::format("level {} node ({}, {}, {}) is off the layout", k, n[0], n[1], n[2]));
    if (acc.isValueOn(coord(n))) internal(name, fmt::format("level {} node ({}, {}, {}) is listed twice", k, n[0], n[1], n[2]));
    acc.setValueOn(coord(n));
  }
  return mask;
}

// Every corner of every leaf cell must be a stored node; no leaf listed twice.
openvdb::MaskGrid::Ptr leafMask(const std::string& name, int k, const AdaptiveBakeLevel& level, const openvdb::MaskGrid& nodes) {
  auto mask = openvdb::MaskGrid::create(false);
  auto acc = mask->getAccessor();
  auto stored = nodes.getConstAccessor();
  for (const auto& c : level.leaves) {
    for (int corner = 0; corner < 8; ++corner) {
      const openvdb::Coord q(c[0] + (corner & 1), c[1] + ((corner >> 1) & 1), c[2] + (corner >> 2));
      if (!stored.isValueOn(q))
        internal(name, fmt::format("level {} leaf cell ({}, {}, {}) has corner ({}, {}, {}) without a stored value", k,
                                   c[0], c[1], c[2], q.x(), q.y(), q.z()));
    }
    if (acc.isValueOn(coord(c))) internal(name, fmt::format("level {} leaf cell ({}, {}, {}) is listed twice", k, c[0], c[1], c[2]));
    acc.setValueOn(coord(c));
  }
  return mask;
}

}  // namespace

openvdb::GridPtrVec makeAdaptiveBakeGrids(const std::string& name, const BakeGridLayout& layout, std::size_t vertexCount,
                                          const std::vector<AdaptiveBakeLevel>& levels, double pruneTolerance) {
  return makeAdaptiveBakeGrids(name, layout, vertexCount, levels, pruneTolerance, 0, vertexCount - 1);
}

openvdb::GridPtrVec makeAdaptiveBakeGrids(const std::string& name, const BakeGridLayout& layout, std::size_t vertexCount,
                                          const std::vector<AdaptiveBakeLevel>& levels, double pruneTolerance,
                                          std::size_t firstVertex, std::size_t lastVertex) {
  initializeOpenVdb();
  if (firstVertex > lastVertex || lastVertex >= vertexCount)
    internal(name, fmt::format("vertices {}-{} are not a range of 0-{}", firstVertex, lastVertex, vertexCount - 1));
  // A partial bake (docs/farm.md): its range's weight grids; the leaf masks with vertex 0.
  const bool whole = firstVertex == 0 && lastVertex + 1 == vertexCount;
  const std::size_t count = lastVertex - firstVertex + 1;
  if (levels.empty() || levels.size() > std::size_t(kBakeMaxLevels))
    internal(name, fmt::format("{} levels (1 to {} allowed)", levels.size(), kBakeMaxLevels));
  openvdb::GridPtrVec grids;
  grids.reserve(levels.size() * (vertexCount + 1));
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const AdaptiveBakeLevel& level = levels[k];
    const int lk = int(k);
    const std::size_t N = level.nodes.size();
    if (level.values.size() != N * count)
      internal(name, fmt::format("level {} has {} values for {} nodes x {} vertices", k, level.values.size(), N, count));
    const openvdb::MaskGrid::Ptr nodes = nodeMask(name, layout, lk, level);
    // A node is stored when one of its weights is (the reader's rows are the union of the
    // level's weight grids): every node must keep one weight above the prune tolerance.
    std::vector<std::uint8_t> kept(N, 0);
    const auto transform = levelTransform(layout, lk);
    for (std::size_t v = firstVertex; v <= lastVertex; ++v) {
      auto grid = openvdb::FloatGrid::create(0.0f);
      grid->setTransform(transform->copy());
      grid->setName(levelGridName(weightGridName(v, vertexCount), lk));
      grid->setGridClass(openvdb::GRID_UNKNOWN);
      grid->insertMeta("cagebake.vertex", openvdb::Int64Metadata(std::int64_t(v)));
      tagLevel(*grid, lk);
      auto acc = grid->getAccessor();
      const float* values = level.values.data() + (v - firstVertex) * N;
      for (std::size_t n = 0; n < N; ++n) {
        if (!std::isfinite(values[n]))
          internal(name, fmt::format("non-finite weight of cage vertex {} at level {} node {}", v, k, n));
        if (!(std::fabs(double(values[n])) >= pruneTolerance)) continue;
        acc.setValue(coord(level.nodes[n]), values[n]);
        kept[n] = 1;
      }
      setGridChecksum(*grid);
      grids.push_back(grid);
    }
    for (std::size_t n = 0; n < N && whole; ++n)  // a part sees only its range's weights
      if (!kept[n])
        internal(name, fmt::format("level {} node ({}, {}, {}) has no weight above the prune tolerance", k,
                                   level.nodes[n][0], level.nodes[n][1], level.nodes[n][2]));
    if (firstVertex != 0) continue;
    openvdb::MaskGrid::Ptr leaves = leafMask(name, lk, level, *nodes);
    leaves->setTransform(transform->copy());
    leaves->setName(leafMaskGridName(lk));
    leaves->setGridClass(openvdb::GRID_UNKNOWN);
    tagLevel(*leaves, lk);
    setGridChecksum(*leaves);
    grids.push_back(leaves);
  }
  return grids;
}

void writeAdaptiveBakeFile(const std::string& path, BakeMetadata meta, const std::vector<AdaptiveBakeLevel>& levels,
                           openvdb::FloatGrid::Ptr sdf, double pruneTolerance) {
  const std::size_t V = meta.cageVertices.size();
  writeAdaptiveBakeFile(path, std::move(meta), levels, std::move(sdf), pruneTolerance, 0, V - 1);
}

void writeAdaptiveBakeFile(const std::string& path, BakeMetadata meta, const std::vector<AdaptiveBakeLevel>& levels,
                           openvdb::FloatGrid::Ptr sdf, double pruneTolerance, std::size_t firstVertex,
                           std::size_t lastVertex, const BakeTrailerWriter& trailer) {
  initializeOpenVdb();
  openvdb::GridPtrVec grids =
      makeAdaptiveBakeGrids(path, meta.layout, meta.cageVertices.size(), levels, pruneTolerance, firstVertex, lastVertex);
  if (firstVertex == 0) {  // a part without vertex 0 has no cage.sdf (docs/farm.md)
    if (!sdf) internal(path, "no cage.sdf grid");
    if (sdf->transform() != *bakeTransform(meta.layout)) internal(path, "cage.sdf has another transform than level 0");
    sdf->setName(kSignedDistanceGridName);
    setGridChecksum(*sdf);
    grids.push_back(sdf);
  }
  meta.formatVersion = kBakeFormatVersionAdaptive;
  meta.pruneTolerance = pruneTolerance;
  meta.levels = int(levels.size());
  meta.levelSamples.clear();
  meta.levelLeaves.clear();
  for (const AdaptiveBakeLevel& level : levels) {
    meta.levelSamples.push_back(std::int64_t(level.nodes.size()));
    meta.levelLeaves.push_back(std::int64_t(level.leaves.size()));
  }
  writeBakeFile(path, meta, grids, trailer);
}

}  // namespace cagebake
