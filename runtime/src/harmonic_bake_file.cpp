// Opening a bake: OpenVDB grids -> the flat BakeSamples table (harmonic_bake_file.h). The only
// runtime translation unit with OpenVDB headers.
#include "cagebake/runtime/harmonic_bake_file_vdb.h"

#include <fmt/format.h>
#include <openvdb/io/File.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <cmath>
#include <cstring>
#include <algorithm>
#include <fstream>
#include <limits>
#include <map>
#include <ostream>
#include <set>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/vec3.h"
#include "adaptive_bake_file.h"
#include "bake_part_table.h"
#include "table_bytes.h"
#include "bake_table.h"
#include "cagebake/grids/huge_pages.h"

namespace cagebake {

struct HarmonicBakeFile::Impl {
  std::string path;
  BakeMetadata metadata;
  BakeSamples samples;
  BakeFileStats stats;
  std::vector<openvdb::FloatGrid::ConstPtr> weightGrids;  // kept only on request
  openvdb::FloatGrid::ConstPtr sdfGrid;
  std::size_t gridBytes = 0;
};

namespace {

using openvdb::Coord;
using openvdb::FloatGrid;
using LeafT = FloatGrid::TreeType::LeafNodeType;
static_assert(LeafT::LOG2DIM == BakeSamples::kBlockLog2, "blocks are OpenVDB leaves");

[[noreturn]] void bad(const std::string& path, const std::string& message, const std::string& hint = {}) {
  throw Error(ExitCode::DataError, path, message, hint);
}

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

void checkTransform(const std::string& path, const std::string& name, const openvdb::math::Transform& xf,
                    const BakeGridLayout& layout) {
  const double h = layout.voxelSize, tol = 1e-9 * h;
  const openvdb::Vec3d o(layout.origin.x, layout.origin.y, layout.origin.z);
  bool ok = xf.isLinear() && (xf.indexToWorld(openvdb::Vec3d(0.0)) - o).length() <= tol;
  for (int a = 0; a < 3 && ok; ++a) {
    openvdb::Vec3d e(0.0);
    e[a] = 1.0;
    openvdb::Vec3d expected = o;
    expected[a] += h;
    ok = (xf.indexToWorld(e) - expected).length() <= tol;
  }
  if (!ok)
    bad(path, fmt::format("grid '{}' has another transform than the bake layout (voxel size {}, origin of sample (0,0,0))",
                          name, h));
}

// A float grid of the bake, checked: its type, the layout's transform, its checksum; active
// tiles (never written by cagebake) are checked against the layout and made voxels. With
// `checksumLater`, a grid without active tiles (every grid cagebake writes) is returned with its
// checksum unchecked, for extractValues to hash its values as it copies them (*checksumLater
// is then set true).
FloatGrid::Ptr checkedFloatGrid(const std::string& path, openvdb::GridBase::Ptr base, const std::string& name,
                                const BakeGridLayout& layout, double* checksumSeconds = nullptr,
                                bool* checksumLater = nullptr) {
  FloatGrid::Ptr grid = openvdb::gridPtrCast<FloatGrid>(base);
  if (!grid) bad(path, fmt::format("grid '{}' is not a float grid (it holds {})", name, base->valueType()));
  checkTransform(path, name, grid->transform(), layout);
  if (checksumLater) {
    *checksumLater = !grid->tree().hasActiveTiles();
    if (*checksumLater) return grid;
  }
  const auto start = std::chrono::steady_clock::now();
  checkGridChecksum(path, *grid);  // OpenVDB files carry no checksum of their own
  if (checksumSeconds) *checksumSeconds += seconds(start);
  if (grid->tree().hasActiveTiles()) {
    // Before voxelizing: a damaged tile could cover far more voxels than the layout has.
    openvdb::CoordBBox box;
    grid->tree().evalActiveVoxelBoundingBox(box);
    if (box.min().x() < 0 || box.min().y() < 0 || box.min().z() < 0 || box.max().x() >= layout.dims[0] ||
        box.max().y() >= layout.dims[1] || box.max().z() >= layout.dims[2])
      bad(path, fmt::format("grid '{}' has values outside the bake's samples (near index {} {} {})", name, box.min().x(),
                            box.min().y(), box.min().z()));
    grid->tree().voxelizeActiveTiles();
  }
  return grid;
}

// Whether checkLeafInRange passes (no throw).
bool leafInRange(const LeafT& leaf, const BakeGridLayout& layout) {
  const Coord o = leaf.origin();
  if (o.x() < 0 || o.y() < 0 || o.z() < 0 || o.x() >= layout.dims[0] || o.y() >= layout.dims[1] || o.z() >= layout.dims[2])
    return false;
  if (o.x() + 8 > layout.dims[0] || o.y() + 8 > layout.dims[1] || o.z() + 8 > layout.dims[2])
    for (auto it = leaf.cbeginValueOn(); it; ++it) {
      const Coord c = it.getCoord();
      if (c.x() >= layout.dims[0] || c.y() >= layout.dims[1] || c.z() >= layout.dims[2]) return false;
    }
  return true;
}

// Every leaf must lie in the layout's sample range (active voxels within dims).
void checkLeafInRange(const std::string& path, const std::string& name, const LeafT& leaf, const BakeGridLayout& layout) {
  const Coord o = leaf.origin();
  if (o.x() < 0 || o.y() < 0 || o.z() < 0 || o.x() >= layout.dims[0] || o.y() >= layout.dims[1] || o.z() >= layout.dims[2])
    bad(path, fmt::format("grid '{}' has values outside the bake's samples (near index {} {} {})", name, o.x(), o.y(), o.z()));
  if (o.x() + 8 > layout.dims[0] || o.y() + 8 > layout.dims[1] || o.z() + 8 > layout.dims[2])
    for (auto it = leaf.cbeginValueOn(); it; ++it) {
      const Coord c = it.getCoord();
      if (c.x() >= layout.dims[0] || c.y() >= layout.dims[1] || c.z() >= layout.dims[2])
        bad(path, fmt::format("grid '{}' has a value outside the bake's samples (index {} {} {})", name, c.x(), c.y(), c.z()));
    }
}

// Calls f(n) for every set bit n of a leaf mask, in increasing order (OpenVDB's beginOn order).
template <class F>
void forEachOn(const LeafT::NodeMaskType& mask, F&& f) {
  for (openvdb::Index w = 0; w < LeafT::NodeMaskType::WORD_COUNT; ++w)
    for (openvdb::Index64 bits = mask.template getWord<openvdb::Index64>(w); bits; bits &= bits - 1)
      f(int(w * 64 + openvdb::Index(__builtin_ctzll(bits))));
}

// One weight grid's active values, leaf by leaf (empty leaves dropped), copied out of the
// OpenVDB tree so that the tree can be freed at once: the next grid read by the same thread
// then reuses its memory instead of faulting in fresh pages (all 118 trees of the Ogre's bake
// at 128 held together are 94 MB of leaf buffers).
struct GridValues {
  std::vector<std::int64_t> block;               // dense block index (blockDims) per leaf
  std::vector<LeafT::NodeMaskType> mask;         // active voxels per leaf
  std::vector<std::uint64_t> first;              // the leaf's first value in values
  const float* values = nullptr;                 // active values, leaf by leaf, in mask order
  std::size_t voxels = 0;
};

// Copies the active values out; with `checksum`, hashes them in the same pass (gridChecksum's
// order: leaf by leaf, set bits in increasing order) and checks the grid's stored checksum
// before any range error, as checkedFloatGrid would have.
GridValues extractValues(const std::string& path, const std::string& name, const FloatGrid& grid,
                         const BakeGridLayout& layout, const std::array<std::int32_t, 3>& blockDims,
                         detail::HugePageArena& arena, bool checksum) {
  GridValues out;
  const auto& tree = grid.tree();
  const std::size_t leaves = tree.leafCount();
  out.block.reserve(leaves);
  out.mask.reserve(leaves);
  out.first.reserve(leaves);
  std::size_t count = 0;
  const LeafT* outOfRange = nullptr;  // the first leaf off the layout (reported after the checksum)
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
    if (!outOfRange) {
      if (!checksum) checkLeafInRange(path, name, *leaf, layout);
      else if (!leafInRange(*leaf, layout)) outOfRange = &*leaf;
    }
    count += leaf->onVoxelCount();
  }
  float* values = arena.allocate(count);
  std::size_t k = 0;
  GridChecksum hash;
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
    if (leaf->isEmpty()) continue;  // no value: nothing to hash either
    const Coord o = leaf->origin();
    out.block.push_back((o.x() >> 3) + std::int64_t(blockDims[0]) * ((o.y() >> 3) + std::int64_t(blockDims[1]) * (o.z() >> 3)));
    out.mask.push_back(leaf->getValueMask());
    out.first.push_back(k);
    const float* data = leaf->buffer().data();
    if (checksum)
      forEachOn(leaf->getValueMask(), [&](int n) {
        hash.value(o.x() + (n >> 6), o.y() + ((n >> 3) & 7), o.z() + (n & 7), data[n]);
        values[k++] = data[n];
      });
    else
      forEachOn(leaf->getValueMask(), [&](int n) { values[k++] = data[n]; });
  }
  if (checksum) {
    if (hash.finish() != storedGridChecksum(path, grid)) throwGridChecksumMismatch(path, grid);
    if (outOfRange) checkLeafInRange(path, name, *outOfRange, layout);
  }
  out.values = values;
  out.voxels = k;
  return out;
}

// Cells the cage surface may touch, as sorted flat cell indices: for every triangle, the cells
// its bounding box meets whose box its plane meets (conservative by 1e-6 voxel; only the point
// classification uses it, and a cell marked needlessly only costs a winding number).
std::vector<std::int64_t> cutCells(const BakeMetadata& meta) {
  const BakeGridLayout& L = meta.layout;
  std::vector<std::int64_t> cells;
  const double h = L.voxelSize, eps = 1e-6;
  const auto toIndex = [&](const Vec3& v) { return (1.0 / h) * (v - L.origin); };
  for (const Triangle& t : meta.cageTriangles) {
    const Vec3 a = toIndex(meta.cageVertices[t[0]]), b = toIndex(meta.cageVertices[t[1]]), c = toIndex(meta.cageVertices[t[2]]);
    const Vec3 n = cross(b - a, c - a);
    const double reach = 0.5 * (std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z)) + eps * norm(n);
    std::int64_t lo[3], hi[3];
    double mn[3], mx[3];
    for (int k = 0; k < 3; ++k) {
      mn[k] = std::min({a[k], b[k], c[k]});
      mx[k] = std::max({a[k], b[k], c[k]});
      lo[k] = std::max<std::int64_t>(0, std::int64_t(std::floor(mn[k] - eps)) - 1);
      hi[k] = std::min<std::int64_t>(L.dims[std::size_t(k)] - 1, std::int64_t(std::floor(mx[k] + eps)));
    }
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
        for (std::int64_t x = lo[0]; x <= hi[0]; ++x) {
          // Cell [x, x+1] meets the bounding box [mn, mx] only if x + 1 >= mn and x <= mx.
          const Vec3 q{double(x) + 0.5, double(y) + 0.5, double(z) + 0.5};
          bool box = true;
          for (int k = 0; k < 3 && box; ++k) box = q[k] + 0.5 + eps >= mn[k] && q[k] - 0.5 - eps <= mx[k];
          if (box && std::fabs(dot(n, q - a)) <= reach) cells.push_back(x + L.dims[0] * (y + std::int64_t(L.dims[1]) * z));
        }
  }
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  return cells;
}

// What buildSamples shares between its steps.
struct TableBuild {
  const std::string& path;
  const BakeGridLayout& L;
  BakeSamples& s;
  std::vector<Coord> slotOrigin;
  std::vector<std::uint8_t> slotValued;

  std::size_t blockIndex(const Coord& o) const {
    return std::size_t((o.x() >> 3) + std::int64_t(s.blockDims[0]) * ((o.y() >> 3) + std::int64_t(s.blockDims[1]) * (o.z() >> 3)));
  }
  Coord cellCoord(std::int64_t f) const {
    return Coord(int(f % L.dims[0]), int((f / L.dims[0]) % L.dims[1]), int(f / (std::int64_t(L.dims[0]) * L.dims[1])));
  }
};

// Blocks with weights (2, else 0), dense over blockDims: those holding a leaf of any weight grid.
std::vector<std::uint8_t> valuedBlocks(const BakeSamples& s, const std::vector<GridValues>& grids) {
  std::vector<std::uint8_t> kind(std::size_t(std::int64_t(s.blockDims[0]) * s.blockDims[1] * s.blockDims[2]), 0);
  for (const GridValues& g : grids)
    for (std::int64_t b : g.block) kind[std::size_t(b)] = 2;
  return kind;
}

// Slots, in block order: blocks with weights (kind 2), their 26 neighbours and blocks with cut
// cells.
void assignSlots(TableBuild& t, std::vector<std::uint8_t> kind, const std::vector<std::int64_t>& cut) {
  BakeSamples& s = t.s;
  const std::int64_t bx = s.blockDims[0], by = s.blockDims[1], bz = s.blockDims[2];
  const std::size_t blocks = std::size_t(bx * by * bz);
  for (std::int64_t k = 0; k < bz; ++k)
    for (std::int64_t j = 0; j < by; ++j)
      for (std::int64_t i = 0; i < bx; ++i) {
        if (kind[std::size_t(i + bx * (j + by * k))] != 2) continue;
        for (std::int64_t dk = std::max<std::int64_t>(0, k - 1); dk <= std::min(bz - 1, k + 1); ++dk)
          for (std::int64_t dj = std::max<std::int64_t>(0, j - 1); dj <= std::min(by - 1, j + 1); ++dj)
            for (std::int64_t di = std::max<std::int64_t>(0, i - 1); di <= std::min(bx - 1, i + 1); ++di) {
              std::uint8_t& n = kind[std::size_t(di + bx * (dj + by * dk))];
              if (n == 0) n = 1;
            }
      }
  for (std::int64_t f : cut) {
    std::uint8_t& k = kind[t.blockIndex(t.cellCoord(f))];
    if (k == 0) k = 1;
  }
  s.blockSlot.assign(blocks, -1);
  for (std::size_t b = 0; b < blocks; ++b) {
    if (!kind[b]) continue;
    s.blockSlot[b] = std::int32_t(t.slotOrigin.size());
    const std::int64_t i = std::int64_t(b) % bx, j = (std::int64_t(b) / bx) % by, k = std::int64_t(b) / (bx * by);
    t.slotOrigin.emplace_back(int(i * 8), int(j * 8), int(k * 8));
    t.slotValued.push_back(kind[b] == 2);
  }
}

// Rows: the union of the weight grids' active voxels, ordered by slot then local index.
void assignRows(TableBuild& t, const std::vector<GridValues>& grids) {
  BakeSamples& s = t.s;
  const std::size_t slots = t.slotOrigin.size();
  std::vector<LeafT::NodeMaskType> valuedMask(slots);
  for (const GridValues& g : grids)
    for (std::size_t l = 0; l < g.block.size(); ++l) valuedMask[std::size_t(s.blockSlot[std::size_t(g.block[l])])] |= g.mask[l];
  std::size_t rows = 0;
  for (const LeafT::NodeMaskType& m : valuedMask) rows += m.countOn();
  detail::assignOnHugePages(s.slotRow, slots * BakeSamples::kBlockVolume, std::int32_t(-1));
  detail::reserveOnHugePages(s.rowSample, rows);
  const std::int64_t nx = t.L.dims[0], nxy = std::int64_t(t.L.dims[0]) * t.L.dims[1];
  for (std::size_t slot = 0; slot < slots; ++slot)
    forEachOn(valuedMask[slot], [&](int n) {
      const Coord c = t.slotOrigin[slot] + LeafT::offsetToLocalCoord(openvdb::Index(n));
      s.slotRow[slot * BakeSamples::kBlockVolume + std::size_t(n)] = std::int32_t(s.rowSample.size());
      s.rowSample.push_back(c.x() + nx * c.y() + nxy * c.z());
    });
  if (s.rowSample.size() > std::size_t(std::numeric_limits<std::int32_t>::max()))
    bad(t.path, "the bake has too many samples for this build");
}

// Weights: row r, column g holds grid g's value at the row's sample (0 where it is inactive:
// a pruned weight). Parallel over slots; each slot's rows are contiguous in the table.
void fillWeights(TableBuild& t, const std::vector<GridValues>& grids, BakeFileStats& stats) {
  BakeSamples& s = t.s;
  const std::size_t V = grids.size(), slots = t.slotOrigin.size(), rows = s.rowSample.size();
  // slotLeaf[slot * V + g]: grid g's leaf in that slot, or -1.
  std::vector<std::int32_t> slotLeaf;
  detail::assignOnHugePages(slotLeaf, slots * V, std::int32_t(-1));
  for (std::size_t g = 0; g < V; ++g)
    for (std::size_t l = 0; l < grids[g].block.size(); ++l)
      slotLeaf[std::size_t(s.blockSlot[std::size_t(grids[g].block[l])]) * V + g] = std::int32_t(l);
  // Fresh zero pages, not written here: each slot's rows are first touched by the thread that
  // fills them (a pruned weight keeps its 0).
  auto store = std::make_shared<std::vector<float, detail::ZeroPageAllocator<float>>>();
  store->resize(rows * V);
  float* const table = store->data();
  s.rowWeights = std::shared_ptr<const float>(store, table);
  s.rowWeightsMapped = false;
  std::vector<double> slotUnityError(slots, 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, slots, 4), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t slot = r.begin(); slot != r.end(); ++slot) {
      if (!t.slotValued[slot]) continue;
      const std::int32_t* slotRows = s.slotRow.data() + slot * BakeSamples::kBlockVolume;
      for (std::size_t g = 0; g < V; ++g) {
        const std::int32_t l = slotLeaf[slot * V + g];
        if (l < 0) continue;
        const GridValues& grid = grids[g];
        const float* v = grid.values + grid.first[std::size_t(l)];
        forEachOn(grid.mask[std::size_t(l)], [&](int n) { table[std::size_t(slotRows[n]) * V + g] = *v++; });
      }
      double worst = 0.0;
      for (int n = 0; n < BakeSamples::kBlockVolume; ++n) {
        if (slotRows[n] < 0) continue;
        const float* w = table + std::size_t(slotRows[n]) * V;
        double sum = 0.0;
        for (std::size_t g = 0; g < V; ++g) sum += w[g];
        worst = std::max(worst, std::fabs(sum - 1.0));
      }
      slotUnityError[slot] = worst;
    }
  });
  for (double e : slotUnityError) stats.maxSampleUnityError = std::max(stats.maxSampleUnityError, e);
  for (const GridValues& g : grids) stats.weightVoxels += g.voxels;
}

// cage.sdf at every sample of every slot (its background off the grid).
void fillSignedDistance(TableBuild& t, const FloatGrid& sdf) {
  BakeSamples& s = t.s;
  const BakeGridLayout& L = t.L;
  const std::size_t slots = t.slotOrigin.size();
  s.outsideSdf = sdf.background();
  if (!(s.outsideSdf > 0.0f)) bad(t.path, "grid 'cage.sdf' has a background that is not positive (outside)");
  detail::assignOnHugePages(s.slotSdf, slots * BakeSamples::kBlockVolume, s.outsideSdf);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, slots, 16), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t slot = r.begin(); slot != r.end(); ++slot) {
      float* out = s.slotSdf.data() + slot * BakeSamples::kBlockVolume;
      if (const LeafT* leaf = sdf.tree().probeConstLeaf(t.slotOrigin[slot])) {
        std::memcpy(out, leaf->buffer().data(), sizeof(float) * BakeSamples::kBlockVolume);
      } else {
        const float v = sdf.tree().getValue(t.slotOrigin[slot]);
        for (int n = 0; n < BakeSamples::kBlockVolume; ++n) out[n] = v;
      }
      // Samples off the grid (a block past dims) are outside.
      const Coord o = t.slotOrigin[slot];
      if (o.x() + 8 > L.dims[0] || o.y() + 8 > L.dims[1] || o.z() + 8 > L.dims[2])
        for (int n = 0; n < BakeSamples::kBlockVolume; ++n) {
          const Coord c = o + LeafT::offsetToLocalCoord(openvdb::Index(n));
          if (c.x() >= L.dims[0] || c.y() >= L.dims[1] || c.z() >= L.dims[2]) out[n] = s.outsideSdf;
        }
    }
  });
}

// Inside flags; an inside sample without weights is an inconsistent bake (version 2: unless a
// coarse level's leaf cell holds it).
void markInside(TableBuild& t, BakeFileStats& stats, const detail::CoarseLevels* coarse) {
  BakeSamples& s = t.s;
  detail::assignOnHugePages(s.rowInside, s.rowSample.size(), std::uint8_t(0));
  for (std::size_t slot = 0; slot < t.slotOrigin.size(); ++slot)
    for (int n = 0; n < BakeSamples::kBlockVolume; ++n) {
      const float d = s.slotSdf[slot * BakeSamples::kBlockVolume + std::size_t(n)];
      const std::int32_t row = s.slotRow[slot * BakeSamples::kBlockVolume + std::size_t(n)];
      if (!(d < 0.0f)) continue;
      if (row < 0) {
        const Coord c = t.slotOrigin[slot] + LeafT::offsetToLocalCoord(openvdb::Index(n));
        if (coarse && coarse->covers(c)) continue;
        bad(t.path, fmt::format("sample ({}, {}, {}) is inside the cage (cage.sdf < 0) but has no weights (damaged or "
                                "inconsistent bake)",
                                c.x(), c.y(), c.z()));
      }
      s.rowInside[std::size_t(row)] = 1;
      ++stats.insideSamples;
    }
  if (stats.insideSamples == 0) bad(t.path, "the bake has no inside sample (cage.sdf is never negative)");
}

// What both ways of opening share after the rows, weights and cage.sdf: the cut-cell flags, the
// inside flags (with their consistency check) and the boundary search structure.
void finishSamples(TableBuild& t, const std::vector<std::int64_t>& cut, BakeFileStats& stats,
                   const detail::CoarseLevels* coarse) {
  BakeSamples& s = t.s;
  detail::assignOnHugePages(s.slotCellCut, t.slotOrigin.size() * BakeSamples::kBlockVolume, std::uint8_t(0));
  for (std::int64_t f : cut) {
    const Coord c = t.cellCoord(f);
    s.slotCellCut[std::size_t(s.blockSlot[t.blockIndex(c)]) * BakeSamples::kBlockVolume +
                  std::size_t(BakeSamples::localIndex(c.x(), c.y(), c.z()))] = 1;
  }
  markInside(t, stats, coarse);
  s.buildBoundary();
  stats.valuedSamples = s.rowSample.size();
  stats.boundarySamples = s.boundaryRows.size();
}

void buildSamples(const std::string& path, const BakeMetadata& meta, const std::vector<GridValues>& grids,
                  const FloatGrid& sdf, const std::vector<std::int64_t>& cut, BakeSamples& s, BakeFileStats& stats,
                  const detail::CoarseLevels* coarse) {
  s.layout = meta.layout;
  s.vertexCount = grids.size();
  for (int a = 0; a < 3; ++a) s.blockDims[std::size_t(a)] = (meta.layout.dims[std::size_t(a)] + 7) >> 3;
  TableBuild t{path, meta.layout, s, {}, {}};
  stats.cutCells = cut.size();
  assignSlots(t, valuedBlocks(s, grids), cut);
  assignRows(t, grids);
  fillWeights(t, grids, stats);
  fillSignedDistance(t, sdf);
  finishSamples(t, cut, stats, coarse);
}

// The table section's rows, weights and cage.sdf (bake_table.h), checked so that they are what
// the grids' path builds: rows strictly in (block, local index) order within the layout (each
// is a slot's), slots derived from the rows' blocks and the cut cells exactly as from the grids
// and equal to the stored ones. The weights stay in the mapped section.
void buildSamplesFromTable(const std::string& path, const BakeMetadata& meta, const detail::BakeTableSection& table,
                           const std::vector<std::int64_t>& cut, BakeSamples& s, BakeFileStats& stats) {
  s.layout = meta.layout;
  s.vertexCount = std::size_t(table.vertexCount);
  for (int a = 0; a < 3; ++a) s.blockDims[std::size_t(a)] = (meta.layout.dims[std::size_t(a)] + 7) >> 3;
  TableBuild t{path, meta.layout, s, {}, {}};
  stats.cutCells = cut.size();
  const BakeGridLayout& L = meta.layout;
  const std::int64_t samples = std::int64_t(L.dims[0]) * L.dims[1] * L.dims[2];
  if (table.rows > std::uint64_t(std::numeric_limits<std::int32_t>::max()))
    bad(path, "the bake has too many samples for this build");
  const std::size_t rows = std::size_t(table.rows);
  std::vector<std::uint8_t> kind(std::size_t(std::int64_t(s.blockDims[0]) * s.blockDims[1] * s.blockDims[2]), 0);
  std::vector<std::int64_t> key(rows);  // block x 512 + local index
  std::int64_t previous = -1;
  for (std::size_t r = 0; r < rows; ++r) {
    const std::int64_t f = table.rowSample[r];
    if (f < 0 || f >= samples) bad(path, fmt::format("the bake's table section has a sample off the layout (row {})", r));
    const Coord c = t.cellCoord(f);
    const std::size_t b = t.blockIndex(c);
    key[r] = std::int64_t(b) * BakeSamples::kBlockVolume + BakeSamples::localIndex(c.x(), c.y(), c.z());
    if (key[r] <= previous) bad(path, fmt::format("the bake's table section has its rows out of order (row {})", r));
    previous = key[r];
    kind[b] = 2;
  }
  assignSlots(t, std::move(kind), cut);
  const std::size_t slots = t.slotOrigin.size();
  bool sameSlots = slots == table.slots;
  for (std::size_t k = 0; k < slots && sameSlots; ++k) sameSlots = std::int64_t(t.blockIndex(t.slotOrigin[k])) == table.slotBlock[k];
  if (!sameSlots) bad(path, "the bake's table section has other blocks than its rows and the cage give (damaged file)");
  detail::assignOnHugePages(s.slotRow, slots * BakeSamples::kBlockVolume, std::int32_t(-1));
  detail::reserveOnHugePages(s.rowSample, rows);
  s.rowSample.assign(table.rowSample, table.rowSample + rows);
  for (std::size_t r = 0; r < rows; ++r) {
    const std::int64_t b = key[r] / BakeSamples::kBlockVolume, n = key[r] % BakeSamples::kBlockVolume;
    s.slotRow[std::size_t(s.blockSlot[std::size_t(b)]) * BakeSamples::kBlockVolume + std::size_t(n)] = std::int32_t(r);
  }
  s.rowWeights = std::shared_ptr<const float>(table.mapping, table.weights);
  s.rowWeightsMapped = true;
  stats.weightVoxels = std::size_t(table.weightVoxels);
  stats.maxSampleUnityError = table.maxSampleUnityError;
  s.outsideSdf = table.outsideSdf;
  if (!(s.outsideSdf > 0.0f)) bad(path, "grid 'cage.sdf' has a background that is not positive (outside)");
  detail::reserveOnHugePages(s.slotSdf, slots * BakeSamples::kBlockVolume);
  s.slotSdf.assign(table.slotSdf, table.slotSdf + slots * BakeSamples::kBlockVolume);
  finishSamples(t, cut, stats, nullptr);
}

// BakeSamples from rows already decoded (bakeSamplesOfRows): the steps of buildSamples, with
// the valued rows sorted into (block, local index) order instead of read from leaf masks.
void buildSamplesFromRows(const std::string& path, const BakeMetadata& meta, const BakeSampleRows& in,
                          const FloatGrid& sdf, BakeSamples& s) {
  s.layout = meta.layout;
  s.vertexCount = in.vertexCount;
  for (int a = 0; a < 3; ++a) s.blockDims[std::size_t(a)] = (meta.layout.dims[std::size_t(a)] + 7) >> 3;
  TableBuild t{path, meta.layout, s, {}, {}};
  const std::vector<std::int64_t> cut = cutCells(meta);
  std::vector<std::uint8_t> kind(std::size_t(std::int64_t(s.blockDims[0]) * s.blockDims[1] * s.blockDims[2]), 0);
  std::vector<std::pair<std::int64_t, std::size_t>> order;  // (block x 512 + local index, input row)
  for (std::size_t r = 0; r < in.rows; ++r) {
    if (in.valued && !in.valued[r]) continue;
    const Coord c = t.cellCoord(in.sample[r]);
    const std::size_t b = t.blockIndex(c);
    kind[b] = 2;
    order.emplace_back(std::int64_t(b) * BakeSamples::kBlockVolume + BakeSamples::localIndex(c.x(), c.y(), c.z()), r);
  }
  if (order.size() > std::size_t(std::numeric_limits<std::int32_t>::max()))
    bad(path, "the bake has too many samples for this build");
  std::sort(order.begin(), order.end());
  assignSlots(t, std::move(kind), cut);
  const std::size_t slots = t.slotOrigin.size(), V = in.vertexCount, rows = order.size();
  detail::assignOnHugePages(s.slotRow, slots * BakeSamples::kBlockVolume, std::int32_t(-1));
  detail::reserveOnHugePages(s.rowSample, rows);
  for (std::size_t r = 0; r < rows; ++r) {
    const std::int64_t b = order[r].first / BakeSamples::kBlockVolume, n = order[r].first % BakeSamples::kBlockVolume;
    s.slotRow[std::size_t(s.blockSlot[std::size_t(b)]) * BakeSamples::kBlockVolume + std::size_t(n)] = std::int32_t(r);
    s.rowSample.push_back(in.sample[order[r].second]);
  }
  auto store = std::make_shared<std::vector<float, detail::ZeroPageAllocator<float>>>();
  store->resize(rows * V);
  float* const table = store->data();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rows, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t row = r.begin(); row != r.end(); ++row)
      std::memcpy(table + row * V, in.weights + order[row].second * V, V * sizeof(float));
  });
  s.rowWeights = std::shared_ptr<const float>(store, table);
  s.rowWeightsMapped = false;
  fillSignedDistance(t, sdf);
  BakeFileStats stats;
  finishSamples(t, cut, stats, nullptr);
}

}  // namespace

namespace {

// The grid of the index named `name` (the first, should a damaged table name it twice), or -1.
std::int64_t findGrid(const BakeFileIndex& index, const std::string& name) {
  for (std::size_t g = 0; g < index.grids.size(); ++g)
    if (index.grids[g].name == name) return std::int64_t(g);
  return -1;
}

// What each reader thread keeps: its grid buffer (sized once for the largest grid: every
// growth would map fresh pages) and the arena its grids' values stay in until the table is built.
struct ReaderState {
  BakeGridReader::Scratch scratch;
  detail::HugePageArena arena;
  double checksumSeconds = 0.0;
};
using ReaderStates = tbb::enumerable_thread_specific<ReaderState>;

// The weight grids, read and checked by the threads one grid at a time (dynamically, so the
// signed distance grid and the cut cells, read alongside, do not unbalance them). A failure is
// reported for the first grid in vertex order, whatever the thread timing: a grid is skipped
// only after a failure at a lower vertex.
void readWeightGrids(const std::string& path, const BakeMetadata& meta, const BakeGridReader& reader,
                     const std::vector<std::size_t>& entries, const std::array<std::int32_t, 3>& blockDims,
                     bool keepGrids, std::vector<GridValues>& values, ReaderStates& states,
                     std::vector<FloatGrid::Ptr>& kept) {
  const std::size_t V = entries.size();
  values.assign(V, GridValues{});
  if (keepGrids) kept.assign(V, nullptr);
  std::vector<std::exception_ptr> failures(V);
  std::size_t largest = 0;
  for (std::size_t v = 0; v < V; ++v) {
    const BakeGridEntry& e = reader.grids()[entries[v]];
    largest = std::max<std::size_t>(largest, std::size_t(e.endOffset - e.descriptorOffset));
  }
  std::atomic<std::size_t> firstFailure{V};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, V, 1), [&](const tbb::blocked_range<std::size_t>& r) {
    ReaderState& state = states.local();
    state.scratch.reserve(largest);
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      if (v > firstFailure.load(std::memory_order_relaxed)) return;
      try {
        const std::string& name = reader.grids()[entries[v]].name;
        bool hashWhileCopying = false;
        FloatGrid::Ptr grid = checkedFloatGrid(path, reader.read(entries[v], state.scratch), name, meta.layout,
                                               &state.checksumSeconds, &hashWhileCopying);
        const auto copyStart = std::chrono::steady_clock::now();
        values[v] = extractValues(path, name, *grid, meta.layout, blockDims, state.arena, hashWhileCopying);
        if (hashWhileCopying) state.checksumSeconds += seconds(copyStart);  // hashing fused with the copy
        if (keepGrids) kept[v] = grid;
      } catch (...) {
        failures[v] = std::current_exception();
        std::size_t seen = firstFailure.load();
        while (v < seen && !firstFailure.compare_exchange_weak(seen, v)) {
        }
      }
    }
  }, tbb::simple_partitioner());
  for (const auto& f : failures)
    if (f) std::rethrow_exception(f);
}

}  // namespace

namespace {

// The grid table's type for a float grid (what OpenVDB's descriptor would check as it decodes).
void checkFloatEntry(const std::string& path, const BakeGridEntry& e) {
  if (e.type != FloatGrid::gridType())
    bad(path, fmt::format("grid '{}' is not a float grid (it holds {})", e.name, e.type));
}

// A bake with a table section (bake_table.h): the weights are mapped from it, not decoded from
// the grids; the cut cells are computed alongside its checksums.
void openFromTable(const std::string& path, const BakeFileIndex& index,
                   const std::vector<std::size_t>& entries, std::size_t sdfEntry, HarmonicBakeFile::Impl& impl,
                   std::chrono::steady_clock::time_point start) {
  for (std::size_t e : entries) checkFloatEntry(path, index.grids[e]);
  checkFloatEntry(path, index.grids[sdfEntry]);
  const BakeMetadata& meta = impl.metadata;
  impl.stats.table = true;
  impl.stats.weightGrids = entries.size();
  std::vector<std::int64_t> cut;
  std::exception_ptr cutFailure;
  detail::BakeTableSection table;
  tbb::task_group alongside;
  alongside.run([&] {
    try {
      cut = cutCells(meta);
    } catch (...) {
      cutFailure = std::current_exception();
    }
  });
  try {
    table = detail::readBakeTableSection(path, index, &impl.stats.secondsChecksum);
  } catch (...) {
    alongside.wait();
    throw;
  }
  alongside.wait();
  if (cutFailure) std::rethrow_exception(cutFailure);
  impl.stats.secondsRead = seconds(start);
  const auto tableStart = std::chrono::steady_clock::now();
  buildSamplesFromTable(path, meta, table, cut, impl.samples, impl.stats);
  impl.stats.secondsTable = seconds(tableStart);
}

}  // namespace

HarmonicBakeFile HarmonicBakeFile::open(const std::string& path, const OpenOptions& options) {
  initializeOpenVdb();
  auto impl = std::make_shared<Impl>();
  impl->path = path;
  const auto start = std::chrono::steady_clock::now();
  // cagebake's strict header and metadata parser first: a damaged or foreign file is refused
  // before OpenVDB reads anything. It also gives the grid table, so no io::File is needed.
  BakeFileIndex index = readBakeFileIndex(path);
  impl->metadata = index.metadata;
  const BakeMetadata& meta = impl->metadata;
  const std::size_t V = meta.cageVertices.size();
  if (meta.partial)  // docs/farm.md
    bad(path, fmt::format("a partial bake (cage vertices {}-{} of 0-{}): merge the parts first", meta.partFirst,
                          meta.partLast, V - 1),
        "cagebake merge PART.vdb... -o BAKE.vdb");
  std::vector<std::size_t> entries(V);
  std::set<std::string> expected;
  // Version 2 (adaptive): level 0 is read as a version-1 bake from "w.<i>_level_0"; the coarse
  // levels beside it (adaptive_bake_file.h).
  const bool adaptive = meta.formatVersion == kBakeFormatVersionAdaptive;
  if (adaptive)
    for (const std::string& name : detail::adaptiveGridNames(meta)) expected.insert(name);
  for (std::size_t v = 0; v < V; ++v) {
    const std::string name = adaptive ? levelGridName(weightGridName(v, V), 0) : weightGridName(v, V);
    const std::int64_t g = findGrid(index, name);
    if (g < 0)
      bad(path, fmt::format("the bake has no grid '{}' (the weights of cage vertex {})", name, v), "re-bake the cage");
    entries[v] = std::size_t(g);
    expected.insert(name);
  }
  const std::int64_t sdfEntry = findGrid(index, kSignedDistanceGridName);
  if (sdfEntry < 0) bad(path, fmt::format("the bake has no grid '{}' (the cage's signed distance)", kSignedDistanceGridName), "re-bake the cage");
  expected.insert(kSignedDistanceGridName);
  for (const BakeGridEntry& e : index.grids)
    if (!expected.count(e.name)) ++impl->stats.otherGrids;
  if (meta.tableVersion > 0 && !adaptive && !options.keepGrids && !options.ignoreTable) {
    openFromTable(path, index, entries, std::size_t(sdfEntry), *impl, start);
    return HarmonicBakeFile(std::move(impl));
  }

  std::array<std::int32_t, 3> blockDims{};
  for (int a = 0; a < 3; ++a) blockDims[std::size_t(a)] = (meta.layout.dims[std::size_t(a)] + 7) >> 3;
  const BakeGridReader reader(path, index);
  // cage.sdf and the cells the cage surface may touch, alongside the weight grids; a failure of
  // cage.sdf is reported first, as when it was read before them.
  FloatGrid::Ptr sdf;
  std::vector<std::int64_t> cut;
  std::exception_ptr sdfFailure;
  tbb::task_group alongside;
  alongside.run([&] {
    try {
      BakeGridReader::Scratch scratch;
      sdf = checkedFloatGrid(path, reader.read(std::size_t(sdfEntry), scratch), kSignedDistanceGridName, meta.layout);
      cut = cutCells(meta);
    } catch (...) {
      sdfFailure = std::current_exception();
    }
  });
  std::vector<GridValues> values;
  ReaderStates readers;  // hold the values until the table is built
  std::vector<FloatGrid::Ptr> kept;
  std::exception_ptr gridFailure;
  try {
    readWeightGrids(path, meta, reader, entries, blockDims, options.keepGrids, values, readers, kept);
  } catch (...) {
    gridFailure = std::current_exception();
  }
  alongside.wait();
  if (sdfFailure) std::rethrow_exception(sdfFailure);
  if (gridFailure) std::rethrow_exception(gridFailure);
  for (const ReaderState& r : readers) impl->stats.secondsChecksum += r.checksumSeconds;
  impl->stats.weightGrids = V;
  detail::CoarseLevels coarse;
  if (adaptive) {
    coarse = detail::readCoarseLevels(path, meta, index, reader);
    impl->stats.weightGrids = V * std::size_t(meta.levels);
  }
  impl->stats.secondsRead = seconds(start);

  const auto tableStart = std::chrono::steady_clock::now();
  buildSamples(path, meta, values, *sdf, cut, impl->samples, impl->stats, adaptive ? &coarse : nullptr);
  if (adaptive) detail::finishAdaptive(path, meta, coarse, impl->samples, impl->stats);
  impl->stats.secondsTable = seconds(tableStart);
  if (options.keepGrids) {
    for (const auto& g : kept) {
      impl->gridBytes += g->memUsage();
      impl->weightGrids.push_back(g);
    }
    impl->gridBytes += sdf->memUsage();
    impl->sdfGrid = sdf;
  }
  return HarmonicBakeFile(std::move(impl));
}

const std::string& HarmonicBakeFile::path() const { return impl_->path; }
const BakeMetadata& HarmonicBakeFile::metadata() const { return impl_->metadata; }
const BakeSamples& HarmonicBakeFile::samples() const { return impl_->samples; }
const BakeFileStats& HarmonicBakeFile::stats() const { return impl_->stats; }
std::size_t HarmonicBakeFile::bytes() const { return impl_->samples.bytes() + impl_->gridBytes; }

const std::vector<openvdb::FloatGrid::ConstPtr>& bakeWeightGrids(const HarmonicBakeFile& bake) {
  return bake.impl().weightGrids;
}
openvdb::FloatGrid::ConstPtr bakeSignedDistanceGrid(const HarmonicBakeFile& bake) { return bake.impl().sdfGrid; }

BakeMetadata readHarmonicBakeMetadata(const std::string& path) { return readBakeMetadata(path); }

BakeSamples bakeSamplesOfRows(const std::string& path, const BakeMetadata& meta, const BakeSampleRows& rows,
                              const FloatGrid& sdf) {
  BakeSamples s;
  buildSamplesFromRows(path, meta, rows, sdf, s);
  return s;
}

void writeBakeTable(std::ostream& os, const BakeMetadata& meta, const openvdb::GridPtrVec& grids) {
  const std::size_t V = meta.cageVertices.size();
  std::map<std::string, std::size_t> vertexOf;
  for (std::size_t v = 0; v < V; ++v) vertexOf[weightGridName(v, V)] = v;
  std::vector<FloatGrid::ConstPtr> weights(V);
  FloatGrid::ConstPtr sdf;
  for (const openvdb::GridBase::Ptr& g : grids) {
    FloatGrid::Ptr grid = openvdb::gridPtrCast<FloatGrid>(g);
    if (!grid) continue;
    if (grid->tree().hasActiveTiles()) {  // as open() reads them: voxels (cagebake writes none)
      grid = grid->deepCopy();
      grid->tree().voxelizeActiveTiles();
    }
    if (grid->getName() == kSignedDistanceGridName) sdf = grid;
    const auto v = vertexOf.find(grid->getName());
    if (v != vertexOf.end()) weights[v->second] = grid;
  }
  const std::string path = "(table section)";
  for (std::size_t v = 0; v < V; ++v)
    if (!weights[v]) throw Error(ExitCode::Internal, path, "internal error: no weight grid " + weightGridName(v, V));
  if (!sdf) throw Error(ExitCode::Internal, path, "internal error: no grid cage.sdf");
  std::array<std::int32_t, 3> blockDims{};
  for (int a = 0; a < 3; ++a) blockDims[std::size_t(a)] = (meta.layout.dims[std::size_t(a)] + 7) >> 3;
  detail::HugePageArena arena;
  std::vector<GridValues> values(V);
  for (std::size_t v = 0; v < V; ++v)
    values[v] = extractValues(path, weightGridName(v, V), *weights[v], meta.layout, blockDims, arena, false);
  BakeSamples samples;
  BakeFileStats stats;
  buildSamples(path, meta, values, *sdf, cutCells(meta), samples, stats, nullptr);
  detail::writeBakeTableSection(os, samples, stats.weightVoxels, stats.maxSampleUnityError);
}

namespace {

// The table build's per-grid input from a part table's arrays (copies of the small per-leaf
// arrays; the values stay in the mapping).
GridValues gridValuesOf(const detail::PartTableGrid& t) {
  static_assert(sizeof(LeafT::NodeMaskType) == 64, "a leaf mask is 8 words");
  GridValues g;
  g.block.assign(t.block, t.block + t.leaves);
  g.mask.resize(std::size_t(t.leaves));
  std::memcpy(static_cast<void*>(g.mask.data()), t.masks, std::size_t(64 * t.leaves));
  g.first.resize(std::size_t(t.leaves));
  std::uint64_t k = 0;
  for (std::size_t l = 0; l < g.mask.size(); ++l) {
    g.first[l] = k;
    k += g.mask[l].countOn();
  }
  g.values = t.value;
  g.voxels = std::size_t(t.values);
  return g;
}

}  // namespace

// The CRC-32 of every grid's bytes as written, read back from the file (in the page cache).
std::vector<std::uint32_t> writtenGridCrcs(const std::string& written) {
  const BakeFileIndex index = readBakeFileIndex(written);
  std::ifstream in(written, std::ios::binary);
  std::vector<std::uint32_t> crcs(index.grids.size());
  std::vector<char> buffer;
  for (std::size_t g = 0; g < index.grids.size(); ++g) {
    const BakeGridEntry& e = index.grids[g];
    buffer.resize(std::size_t(e.endOffset - e.descriptorOffset));
    in.seekg(std::streamoff(e.descriptorOffset));
    in.read(buffer.data(), std::streamsize(buffer.size()));
    if (!in) throw Error(ExitCode::CannotCreate, written, "cannot read the part back for its checksums");
    crcs[g] = detail::crc32Of(buffer.data(), buffer.size());
  }
  return crcs;
}

void writeAdaptivePartTable(std::ostream& os, const std::string& written, const BakeMetadata& meta) {
  detail::writePartTableSection(os, writtenGridCrcs(written), meta.partFirst, {});
}

void writeBakePartTable(std::ostream& os, const std::string& written, const BakeMetadata& meta,
                        const openvdb::GridPtrVec& grids) {
  const std::size_t V = meta.cageVertices.size();
  const std::int64_t first = meta.partFirst, n = meta.partLast - meta.partFirst + 1;
  std::map<std::string, std::size_t> slotOf;
  for (std::int64_t k = 0; k < n; ++k) slotOf[weightGridName(std::size_t(first + k), V)] = std::size_t(k);
  const std::size_t count = std::size_t(n);
  std::vector<FloatGrid::ConstPtr> weights(count);
  for (const openvdb::GridBase::Ptr& g : grids) {
    const auto it = slotOf.find(g->getName());
    if (it != slotOf.end()) weights[it->second] = openvdb::gridConstPtrCast<FloatGrid>(g);
  }
  const std::string path = "(part table)";
  std::array<std::int32_t, 3> blockDims{};
  for (int a = 0; a < 3; ++a) blockDims[std::size_t(a)] = (meta.layout.dims[std::size_t(a)] + 7) >> 3;
  detail::HugePageArena arena;
  std::vector<GridValues> values(count);
  std::vector<detail::PartTableGrid> table(count);
  for (std::size_t k = 0; k < values.size(); ++k) {
    const std::string name = weightGridName(std::size_t(first) + k, V);
    if (!weights[k] || weights[k]->tree().hasActiveTiles())  // cagebake writes voxels only
      throw Error(ExitCode::Internal, path, "internal error: no voxel weight grid " + name);
    values[k] = extractValues(path, name, *weights[k], meta.layout, blockDims, arena, false);
    table[k] = {values[k].block.size(), values[k].voxels, values[k].block.data(),
                reinterpret_cast<const std::uint64_t*>(values[k].mask.data()), values[k].values};
  }
  detail::writePartTableSection(os, writtenGridCrcs(written), first, table);
}

BakePartTable::BakePartTable(const std::string& path, const BakeFileIndex& idx) : index(&idx) {
  std::uint64_t blocks = 1;
  for (int a = 0; a < 3; ++a) blocks *= std::uint64_t((idx.metadata.layout.dims[std::size_t(a)] + 7) >> 3);
  view = std::make_shared<const detail::PartTableView>(detail::mapPartTable(path, idx, blocks));
}

const char* BakePartTable::bytes() const { return view->file; }

bool BakePartTable::gridIntact(std::size_t entry) const {
  const BakeGridEntry& e = index->grids.at(entry);
  return detail::crc32Of(view->file + e.descriptorOffset, e.endOffset - e.descriptorOffset) == view->gridCrcs.at(entry);
}

void writeBakeTableFromParts(std::ostream& os, const BakeMetadata& meta, const std::vector<const BakePartTable*>& parts,
                             const openvdb::FloatGrid& sdfGrid) {
  const std::string path = "(table section)";
  std::vector<GridValues> values;
  values.reserve(meta.cageVertices.size());
  for (const BakePartTable* p : parts)
    for (const detail::PartTableGrid& t : p->view->grids) values.push_back(gridValuesOf(t));
  if (values.size() != meta.cageVertices.size()) throw Error(ExitCode::Internal, path, "internal error: parts do not cover the cage");
  FloatGrid::ConstPtr sdf = sdfGrid.copy();
  if (sdfGrid.tree().hasActiveTiles()) {  // as writeBakeTable
    FloatGrid::Ptr voxels = sdfGrid.deepCopy();
    voxels->tree().voxelizeActiveTiles();
    sdf = voxels;
  }
  BakeSamples samples;
  BakeFileStats stats;
  buildSamples(path, meta, values, *sdf, cutCells(meta), samples, stats, nullptr);
  detail::writeBakeTableSection(os, samples, stats.weightVoxels, stats.maxSampleUnityError);
}

bool hasOpenVdbMagic(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::int32_t magic = 0;
  in.read(reinterpret_cast<char*>(&magic), sizeof magic);
  return in.gcount() == sizeof magic && magic == openvdb::OPENVDB_MAGIC;
}

BakeFileSummary describeBakeFile(const std::string& path) {
  initializeOpenVdb();
  BakeFileSummary out;
  out.metadata = readBakeMetadata(path);  // strict, before OpenVDB reads anything
  // A bake cut short (or extended) past its grids is damaged too: its table section's footer.
  if (out.metadata.tableVersion > 0) detail::checkBakeTableFooter(path, readBakeFileIndex(path));
  try {
    openvdb::io::File file(path);
    file.setCopyMaxBytes(0);
    file.open(true);
    const openvdb::GridPtrVecPtr grids = file.readAllGridMetadata();
    std::set<std::string> names;
    for (const auto& g : *grids) {
      BakeFileSummary::Grid d;
      d.name = g->getName();
      d.valueType = g->valueType();
      d.gridClass = openvdb::GridBase::gridClassToString(g->getGridClass());
      if (const auto count = g->getMetadata<openvdb::Int64Metadata>(openvdb::GridBase::META_FILE_VOXEL_COUNT))
        d.activeVoxels = count->value();
      names.insert(d.name);
      out.grids.push_back(d);
    }
    const std::size_t V = out.metadata.cageVertices.size();
    for (int k = 0; k < out.metadata.levels; ++k)
      for (std::size_t v = 0; v < V; ++v) {
        const std::string name = weightGridName(v, V);
        if (!names.count(out.metadata.formatVersion == kBakeFormatVersionAdaptive ? levelGridName(name, k) : name))
          ++out.missingWeightGrids;
      }
    out.hasSignedDistance = names.count(kSignedDistanceGridName) > 0;
    file.close();
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throwReadFailure(path, "not a readable OpenVDB file", e);
  }
  return out;
}

}  // namespace cagebake
