// Version-2 (adaptive) bake files: building and writing the per-level grids
// (adaptive_bake_file_vdb.h).
#include "cagebake/grids/adaptive_bake_file_vdb.h"

#include <fmt/format.h>

#include <tbb/parallel_for.h>

#include <cmath>

#include "cagebake/grids/bake_grid_spool.h"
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


// The weight grid of vertex v at level k from its values in the level's node order (checked
// finite by the caller): every value of magnitude >= pruneTolerance, set in node order.
openvdb::FloatGrid::Ptr weightGrid(const BakeGridLayout& layout, int k, std::size_t v, std::size_t vertexCount,
                                   const AdaptiveBakeLevel& level, const float* values, double pruneTolerance) {
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setTransform(levelTransform(layout, k)->copy());  // copy() simplifies the map (its scale from the matrix, ulps off): the bytes every bake has
  grid->setName(levelGridName(weightGridName(v, vertexCount), k));
  grid->setGridClass(openvdb::GRID_UNKNOWN);
  grid->insertMeta("cagebake.vertex", openvdb::Int64Metadata(std::int64_t(v)));
  tagLevel(*grid, k);
  auto acc = grid->getAccessor();
  for (std::size_t n = 0; n < level.nodes.size(); ++n)
    if (std::fabs(double(values[n])) >= pruneTolerance) acc.setValue(coord(level.nodes[n]), values[n]);
  setGridChecksum(*grid);
  return grid;
}

// Level k's leaf mask, checked against its stored nodes (nodeMask, leafMask).
openvdb::MaskGrid::Ptr checkedLeafMask(const std::string& name, const BakeGridLayout& layout, int k, const AdaptiveBakeLevel& level) {
  const openvdb::MaskGrid::Ptr nodes = nodeMask(name, layout, k, level);
  openvdb::MaskGrid::Ptr leaves = leafMask(name, k, level, *nodes);
  leaves->setTransform(levelTransform(layout, k)->copy());
  leaves->setName(leafMaskGridName(k));
  leaves->setGridClass(openvdb::GRID_UNKNOWN);
  tagLevel(*leaves, k);
  setGridChecksum(*leaves);
  return leaves;
}

}  // namespace

openvdb::GridPtrVec makeAdaptiveBakeGrids(const std::string& name, const BakeGridLayout& layout, std::size_t vertexCount,
                                          const std::vector<AdaptiveBakeLevel>& levels, double pruneTolerance) {
  return makeAdaptiveBakeGrids(name, layout, vertexCount, levels, pruneTolerance, 0, vertexCount - 1);
}

AdaptiveBakeWriter::AdaptiveBakeWriter(const std::string& path, const BakeGridLayout& layout, std::size_t vertexCount,
                                       const std::vector<AdaptiveBakeLevel>& levels, double pruneTolerance,
                                       std::size_t firstVertex, std::size_t lastVertex)
    : path_(path), layout_(layout), vertexCount_(vertexCount), levels_(levels), prune_(pruneTolerance),
      first_(firstVertex), last_(lastVertex) {
  initializeOpenVdb();
  if (firstVertex > lastVertex || lastVertex >= vertexCount)
    internal(path, fmt::format("vertices {}-{} are not a range of 0-{}", firstVertex, lastVertex, vertexCount - 1));
  if (levels.empty() || levels.size() > std::size_t(kBakeMaxLevels))
    internal(path, fmt::format("{} levels (1 to {} allowed)", levels.size(), kBakeMaxLevels));
  // Sections in file order: per level its weight grids, then its leaf mask; cage.sdf last.
  spool_ = std::make_unique<BakeGridSpool>(path, 2 * int(levels.size()) + 1);
  next_.assign(levels.size(), firstVertex);
  kept_.resize(levels.size());
  for (std::size_t k = 0; k < levels.size(); ++k) {
    kept_[k].assign(levels[k].nodes.size(), 0);
    const openvdb::MaskGrid::Ptr leaves = checkedLeafMask(path, layout, int(k), levels[k]);
    if (firstVertex == 0) spool_->append(leafSection(int(k)), leaves);  // a part without vertex 0 has none
  }
}

AdaptiveBakeWriter::~AdaptiveBakeWriter() = default;

void AdaptiveBakeWriter::addWeights(int k, std::size_t first, std::size_t count, const float* values) {
  if (k < 0 || std::size_t(k) >= levels_.size()) internal(path_, fmt::format("weights for level {} of {}", k, levels_.size()));
  if (first != next_[std::size_t(k)] || first + count > last_ + 1)
    internal(path_, fmt::format("level {} weights of vertices {}-{} out of order (next {}, last {})", k, first,
                                first + count - 1, next_[std::size_t(k)], last_));
  const AdaptiveBakeLevel& level = levels_[std::size_t(k)];
  const std::size_t N = level.nodes.size();
  // A node is stored when one of its weights is (the reader's rows are the union of the
  // level's weight grids): write() checks that every node kept one above the prune tolerance.
  std::vector<std::uint8_t>& kept = kept_[std::size_t(k)];
  for (std::size_t c = 0; c < count; ++c)
    for (std::size_t n = 0; n < N; ++n) {
      const float w = values[c * N + n];
      if (!std::isfinite(w)) internal(path_, fmt::format("non-finite weight of cage vertex {} at level {} node {}", first + c, k, n));
      if (std::fabs(double(w)) >= prune_) kept[n] = 1;
    }
  // The grids in parallel (each one in node order, as a serial build), spooled in vertex order.
  std::vector<openvdb::FloatGrid::Ptr> grids(count);
  tbb::parallel_for(std::size_t(0), count, [&](std::size_t c) {
    grids[c] = weightGrid(layout_, k, first + c, vertexCount_, level, values + c * N, prune_);
  });
  for (std::size_t c = 0; c < count; ++c) {
    spool_->append(weightSection(k), grids[c]);
    grids[c].reset();
  }
  next_[std::size_t(k)] = first + count;
}

void AdaptiveBakeWriter::write(BakeMetadata meta, openvdb::FloatGrid::Ptr sdf, const BakeTrailerWriter& trailer) {
  const bool whole = first_ == 0 && last_ + 1 == vertexCount_;
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    if (next_[k] != last_ + 1)
      internal(path_, fmt::format("level {} has weights of vertices {}-{} only (of {}-{})", k, first_, next_[k] - 1, first_, last_));
    const AdaptiveBakeLevel& level = levels_[k];
    for (std::size_t n = 0; n < level.nodes.size() && whole; ++n)  // a part sees only its range's weights
      if (!kept_[k][n])
        internal(path_, fmt::format("level {} node ({}, {}, {}) has no weight above the prune tolerance", k,
                                    level.nodes[n][0], level.nodes[n][1], level.nodes[n][2]));
  }
  if (first_ == 0) {  // a part without vertex 0 has no cage.sdf (docs/farm.md)
    if (!sdf) internal(path_, "no cage.sdf grid");
    if (sdf->transform() != *bakeTransform(meta.layout)) internal(path_, "cage.sdf has another transform than level 0");
    sdf->setName(kSignedDistanceGridName);
    setGridChecksum(*sdf);
    spool_->append(2 * int(levels_.size()), sdf);
  }
  meta.formatVersion = kBakeFormatVersionAdaptive;
  meta.pruneTolerance = prune_;
  meta.levels = int(levels_.size());
  meta.levelSamples.clear();
  meta.levelLeaves.clear();
  for (const AdaptiveBakeLevel& level : levels_) {
    meta.levelSamples.push_back(std::int64_t(level.nodes.size()));
    meta.levelLeaves.push_back(std::int64_t(level.leaves.size()));
  }
  writeBakeFileFromSpool(path_, meta, *spool_, trailer);
}

std::uint64_t AdaptiveBakeWriter::spooledBytes() const { return spool_->bytes(); }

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
    const openvdb::MaskGrid::Ptr leaves = checkedLeafMask(name, layout, lk, level);
    std::vector<std::uint8_t> kept(N, 0);
    for (std::size_t v = firstVertex; v <= lastVertex; ++v) {
      const float* values = level.values.data() + (v - firstVertex) * N;
      for (std::size_t n = 0; n < N; ++n) {
        if (!std::isfinite(values[n]))
          internal(name, fmt::format("non-finite weight of cage vertex {} at level {} node {}", v, k, n));
        if (std::fabs(double(values[n])) >= pruneTolerance) kept[n] = 1;
      }
      grids.push_back(weightGrid(layout, lk, v, vertexCount, level, values, pruneTolerance));
    }
    for (std::size_t n = 0; n < N && whole; ++n)
      if (!kept[n])
        internal(name, fmt::format("level {} node ({}, {}, {}) has no weight above the prune tolerance", k,
                                   level.nodes[n][0], level.nodes[n][1], level.nodes[n][2]));
    if (firstVertex == 0) grids.push_back(leaves);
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
  AdaptiveBakeWriter writer(path, meta.layout, meta.cageVertices.size(), levels, pruneTolerance, firstVertex, lastVertex);
  const std::size_t count = lastVertex - firstVertex + 1;
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const std::size_t N = levels[k].nodes.size();
    if (levels[k].values.size() != N * count)
      internal(path, fmt::format("level {} has {} values for {} nodes x {} vertices", k, levels[k].values.size(), N, count));
    writer.addWeights(int(k), firstVertex, count, levels[k].values.data());
  }
  writer.write(std::move(meta), std::move(sdf), trailer);
}

}  // namespace cagebake
