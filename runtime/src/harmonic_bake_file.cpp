// Opening a bake: OpenVDB grids -> the flat BakeSamples table (harmonic_bake_file.h). The only
// runtime translation unit with OpenVDB headers.
#include "cagebake/runtime/harmonic_bake_file_vdb.h"

#include <openvdb/io/File.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <exception>
#include <cmath>
#include <cstring>
#include <algorithm>
#include <fstream>
#include <limits>
#include <set>

#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/vec3.h"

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
    bad(path, "grid '" + name + "' has another transform than the bake layout (voxel size " + std::to_string(h) +
                  ", origin of sample (0,0,0))");
}

FloatGrid::Ptr readFloatGrid(openvdb::io::File& file, const std::string& path, const std::string& name,
                             const BakeGridLayout& layout, const std::string& what, double* checksumSeconds = nullptr) {
  if (!file.hasGrid(name)) bad(path, "the bake has no grid '" + name + "' (" + what + ")", "re-bake the cage");
  openvdb::GridBase::Ptr base = file.readGrid(name);
  FloatGrid::Ptr grid = openvdb::gridPtrCast<FloatGrid>(base);
  if (!grid) bad(path, "grid '" + name + "' is not a float grid (it holds " + base->valueType() + ")");
  checkTransform(path, name, grid->transform(), layout);
  const auto start = std::chrono::steady_clock::now();
  checkGridChecksum(path, *grid);      // OpenVDB files carry no checksum of their own
  if (checksumSeconds) *checksumSeconds += seconds(start);
  grid->tree().voxelizeActiveTiles();  // weights are never constant over a tile; be safe anyway
  return grid;
}

// Every leaf must lie in the layout's sample range (active voxels within dims).
void checkLeafInRange(const std::string& path, const std::string& name, const LeafT& leaf, const BakeGridLayout& layout) {
  const Coord o = leaf.origin();
  if (o.x() < 0 || o.y() < 0 || o.z() < 0 || o.x() >= layout.dims[0] || o.y() >= layout.dims[1] || o.z() >= layout.dims[2])
    bad(path, "grid '" + name + "' has values outside the bake's samples (near index " + std::to_string(o.x()) + " " +
                  std::to_string(o.y()) + " " + std::to_string(o.z()) + ")");
  if (o.x() + 8 > layout.dims[0] || o.y() + 8 > layout.dims[1] || o.z() + 8 > layout.dims[2])
    for (auto it = leaf.cbeginValueOn(); it; ++it) {
      const Coord c = it.getCoord();
      if (c.x() >= layout.dims[0] || c.y() >= layout.dims[1] || c.z() >= layout.dims[2])
        bad(path, "grid '" + name + "' has a value outside the bake's samples (index " + std::to_string(c.x()) + " " +
                      std::to_string(c.y()) + " " + std::to_string(c.z()) + ")");
    }
}

void buildSamples(const std::string& path, const BakeMetadata& meta, const std::vector<FloatGrid::Ptr>& weights,
                  const FloatGrid& sdf, BakeSamples& s, BakeFileStats& stats) {
  const BakeGridLayout& L = meta.layout;
  const std::size_t V = weights.size();
  s.layout = L;
  s.vertexCount = V;
  for (int a = 0; a < 3; ++a) s.blockDims[std::size_t(a)] = (L.dims[std::size_t(a)] + 7) >> 3;
  const std::int64_t bx = s.blockDims[0], by = s.blockDims[1], bz = s.blockDims[2];
  const std::size_t blocks = std::size_t(bx * by * bz);
  auto blockIndex = [&](const Coord& o) { return std::size_t((o.x() >> 3) + bx * ((o.y() >> 3) + by * (o.z() >> 3))); };

  // 0. Cells the cage surface may touch: for every triangle, the cells its bounding box meets
  //    whose box its plane meets (conservative by 1e-6 voxel; only the point classification
  //    uses it, and a cell marked needlessly only costs a winding number).
  std::vector<std::int64_t> cutCells;
  {
    const double h = L.voxelSize, eps = 1e-6;
    const auto toIndex = [&](const Vec3& v) { return (1.0 / h) * (v - L.origin); };
    for (const Triangle& t : meta.cageTriangles) {
      const Vec3 a = toIndex(meta.cageVertices[t[0]]), b = toIndex(meta.cageVertices[t[1]]), c = toIndex(meta.cageVertices[t[2]]);
      const Vec3 n = cross(b - a, c - a);
      const double reach = 0.5 * (std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z)) + eps * norm(n);
      std::int64_t lo[3], hi[3];
      for (int k = 0; k < 3; ++k) {
        const double mn = std::min({a[k], b[k], c[k]}) - eps, mx = std::max({a[k], b[k], c[k]}) + eps;
        lo[k] = std::max<std::int64_t>(0, std::int64_t(std::floor(mn)) - 1);
        hi[k] = std::min<std::int64_t>(L.dims[std::size_t(k)] - 1, std::int64_t(std::floor(mx)));
      }
      for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
        for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
          for (std::int64_t x = lo[0]; x <= hi[0]; ++x) {
            // Cell [x, x+1] meets the bounding box [mn, mx] only if x + 1 >= mn and x <= mx.
            const Vec3 q{double(x) + 0.5, double(y) + 0.5, double(z) + 0.5};
            bool box = true;
            for (int k = 0; k < 3 && box; ++k)
              box = q[k] + 0.5 + eps >= std::min({a[k], b[k], c[k]}) && q[k] - 0.5 - eps <= std::max({a[k], b[k], c[k]});
            if (box && std::fabs(dot(n, q - a)) <= reach) cutCells.push_back(x + L.dims[0] * (y + std::int64_t(L.dims[1]) * z));
          }
    }
    std::sort(cutCells.begin(), cutCells.end());
    cutCells.erase(std::unique(cutCells.begin(), cutCells.end()), cutCells.end());
    stats.cutCells = cutCells.size();
  }
  const auto cellCoord = [&](std::int64_t f) {
    return Coord(int(f % L.dims[0]), int((f / L.dims[0]) % L.dims[1]), int(f / (std::int64_t(L.dims[0]) * L.dims[1])));
  };

  // 1. Blocks with weights (2), their neighbours and blocks with cut cells (1); slots in block order.
  std::vector<std::uint8_t> kind(blocks, 0);
  for (std::size_t g = 0; g < V; ++g)
    for (auto leaf = weights[g]->tree().cbeginLeaf(); leaf; ++leaf) {
      checkLeafInRange(path, weights[g]->getName(), *leaf, L);
      if (!leaf->isEmpty()) kind[blockIndex(leaf->origin())] = 2;
      stats.weightVoxels += leaf->onVoxelCount();
    }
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
  for (std::int64_t f : cutCells) {
    std::uint8_t& k = kind[blockIndex(cellCoord(f))];
    if (k == 0) k = 1;
  }
  s.blockSlot.assign(blocks, -1);
  std::vector<Coord> slotOrigin;
  std::vector<std::uint8_t> slotValued;
  for (std::size_t b = 0; b < blocks; ++b) {
    if (!kind[b]) continue;
    s.blockSlot[b] = std::int32_t(slotOrigin.size());
    const std::int64_t i = std::int64_t(b) % bx, j = (std::int64_t(b) / bx) % by, k = std::int64_t(b) / (bx * by);
    slotOrigin.emplace_back(int(i * 8), int(j * 8), int(k * 8));
    slotValued.push_back(kind[b] == 2);
  }
  const std::size_t slots = slotOrigin.size();

  // 2. The union of the weight grids' active voxels: the valued samples, one row each.
  std::vector<LeafT::NodeMaskType> valuedMask(slots);
  for (std::size_t g = 0; g < V; ++g)
    for (auto leaf = weights[g]->tree().cbeginLeaf(); leaf; ++leaf)
      valuedMask[std::size_t(s.blockSlot[blockIndex(leaf->origin())])] |= leaf->getValueMask();
  s.slotRow.assign(slots * BakeSamples::kBlockVolume, -1);
  const std::int64_t nx = L.dims[0], nxy = std::int64_t(L.dims[0]) * L.dims[1];
  for (std::size_t slot = 0; slot < slots; ++slot)
    for (auto bit = valuedMask[slot].beginOn(); bit; ++bit) {
      const Coord c = slotOrigin[slot] + LeafT::offsetToLocalCoord(bit.pos());
      s.slotRow[slot * BakeSamples::kBlockVolume + bit.pos()] = std::int32_t(s.rowSample.size());
      s.rowSample.push_back(c.x() + nx * c.y() + nxy * c.z());
    }
  const std::size_t rows = s.rowSample.size();
  if (rows > std::size_t(std::numeric_limits<std::int32_t>::max())) bad(path, "the bake has too many samples for this build");

  // 3. Weights: each valued slot's rows (contiguous in the table) get every grid's values there
  //    (OpenVDB's getValue: a leaf's stored value, else the tile's or the background).
  s.rowWeights.assign(rows * V, 0.0f);
  std::vector<double> slotUnityError(slots, 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, slots, 2), [&](const tbb::blocked_range<std::size_t>& r) {
    constexpr std::size_t kTile = 16;  // grids per pass: 16 floats = one cache line of a row
    const float* source[kTile];
    float tileValue[kTile];
    for (std::size_t slot = r.begin(); slot != r.end(); ++slot) {
      if (!slotValued[slot]) continue;
      const std::int32_t* slotRows = s.slotRow.data() + slot * BakeSamples::kBlockVolume;
      for (std::size_t g0 = 0; g0 < V; g0 += kTile) {
        const std::size_t count = std::min(kTile, V - g0);
        for (std::size_t t = 0; t < count; ++t) {
          const auto& tree = weights[g0 + t]->tree();
          const LeafT* leaf = tree.probeConstLeaf(slotOrigin[slot]);
          source[t] = leaf ? leaf->buffer().data() : nullptr;
          tileValue[t] = leaf ? 0.0f : tree.getValue(slotOrigin[slot]);
        }
        for (int n = 0; n < BakeSamples::kBlockVolume; ++n) {
          if (slotRows[n] < 0) continue;
          float* out = s.rowWeights.data() + std::size_t(slotRows[n]) * V + g0;
          for (std::size_t t = 0; t < count; ++t) out[t] = source[t] ? source[t][n] : tileValue[t];
        }
      }
      double worst = 0.0;
      for (int n = 0; n < BakeSamples::kBlockVolume; ++n) {
        if (slotRows[n] < 0) continue;
        const float* w = s.rowWeights.data() + std::size_t(slotRows[n]) * V;
        double sum = 0.0;
        for (std::size_t g = 0; g < V; ++g) sum += w[g];
        worst = std::max(worst, std::fabs(sum - 1.0));
      }
      slotUnityError[slot] = worst;
    }
  });
  for (double e : slotUnityError) stats.maxSampleUnityError = std::max(stats.maxSampleUnityError, e);

  // 4. cage.sdf at every sample of every slot.
  s.outsideSdf = sdf.background();
  if (!(s.outsideSdf > 0.0f)) bad(path, "grid 'cage.sdf' has a background that is not positive (outside)");
  s.slotSdf.assign(slots * BakeSamples::kBlockVolume, s.outsideSdf);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, slots, 16), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t slot = r.begin(); slot != r.end(); ++slot) {
      float* out = s.slotSdf.data() + slot * BakeSamples::kBlockVolume;
      if (const LeafT* leaf = sdf.tree().probeConstLeaf(slotOrigin[slot])) {
        std::memcpy(out, leaf->buffer().data(), sizeof(float) * BakeSamples::kBlockVolume);
      } else {
        const float v = sdf.tree().getValue(slotOrigin[slot]);
        for (int n = 0; n < BakeSamples::kBlockVolume; ++n) out[n] = v;
      }
      // Samples off the grid (a block past dims) are outside.
      const Coord o = slotOrigin[slot];
      if (o.x() + 8 > L.dims[0] || o.y() + 8 > L.dims[1] || o.z() + 8 > L.dims[2])
        for (int n = 0; n < BakeSamples::kBlockVolume; ++n) {
          const Coord c = o + LeafT::offsetToLocalCoord(openvdb::Index(n));
          if (c.x() >= L.dims[0] || c.y() >= L.dims[1] || c.z() >= L.dims[2]) out[n] = s.outsideSdf;
        }
    }
  });

  s.slotCellCut.assign(slots * BakeSamples::kBlockVolume, 0);
  for (std::int64_t f : cutCells) {
    const Coord c = cellCoord(f);
    s.slotCellCut[std::size_t(s.blockSlot[blockIndex(c)]) * BakeSamples::kBlockVolume +
                  std::size_t(BakeSamples::localIndex(c.x(), c.y(), c.z()))] = 1;
  }

  // 5. Inside flags; an inside sample without weights is an inconsistent bake.
  s.rowInside.assign(rows, 0);
  for (std::size_t slot = 0; slot < slots; ++slot)
    for (int n = 0; n < BakeSamples::kBlockVolume; ++n) {
      const float d = s.slotSdf[slot * BakeSamples::kBlockVolume + std::size_t(n)];
      const std::int32_t row = s.slotRow[slot * BakeSamples::kBlockVolume + std::size_t(n)];
      if (!(d < 0.0f)) continue;
      if (row < 0) {
        const Coord c = slotOrigin[slot] + LeafT::offsetToLocalCoord(openvdb::Index(n));
        bad(path, "sample (" + std::to_string(c.x()) + ", " + std::to_string(c.y()) + ", " + std::to_string(c.z()) +
                      ") is inside the cage (cage.sdf < 0) but has no weights (damaged or inconsistent bake)");
      }
      s.rowInside[std::size_t(row)] = 1;
      ++stats.insideSamples;
    }
  if (stats.insideSamples == 0) bad(path, "the bake has no inside sample (cage.sdf is never negative)");
  s.buildBoundary();
  stats.valuedSamples = rows;
  stats.boundarySamples = s.boundaryRows.size();
}

}  // namespace

HarmonicBakeFile HarmonicBakeFile::open(const std::string& path, const OpenOptions& options) {
  initializeOpenVdb();
  auto impl = std::make_shared<Impl>();
  impl->path = path;
  const auto start = std::chrono::steady_clock::now();
  std::vector<FloatGrid::Ptr> weights;
  FloatGrid::Ptr sdf;
  // cagebake's strict header and metadata parser first: a damaged or foreign file is refused
  // before OpenVDB reads anything.
  impl->metadata = readBakeMetadata(path);
  try {
    openvdb::io::File file(path);
    file.setCopyMaxBytes(0);
    file.open(false);  // no delayed loading: every voxel is read now
    const std::size_t V = impl->metadata.cageVertices.size();
    std::set<std::string> expected;
    std::vector<std::string> names(V);
    for (std::size_t v = 0; v < V; ++v) {
      names[v] = weightGridName(v, V);
      expected.insert(names[v]);
      if (!file.hasGrid(names[v]))
        bad(path, "the bake has no grid '" + names[v] + "' (the weights of cage vertex " + std::to_string(v) + ")",
            "re-bake the cage");
    }
    expected.insert(kSignedDistanceGridName);
    for (auto it = file.beginName(); it != file.endName(); ++it)
      if (!expected.count(*it)) ++impl->stats.otherGrids;
    sdf = readFloatGrid(file, path, kSignedDistanceGridName, impl->metadata.layout, "the cage's signed distance");
    file.close();
    // Decompressing is most of the time: a few readers, each with its own io::File, read
    // contiguous ranges of the weight grids (an io::File is not shared between threads).
    weights.resize(V);
    const std::size_t readers = std::max<std::size_t>(1, std::min<std::size_t>(4, std::min<std::size_t>(
        V, std::size_t(tbb::this_task_arena::max_concurrency()))));
    // A failure is reported for the first grid in vertex order, whatever the thread timing.
    std::vector<std::exception_ptr> failures(V);
    std::vector<double> checksumSeconds(readers, 0.0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, readers, 1), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t reader = r.begin(); reader != r.end(); ++reader) {
        openvdb::io::File part(path);
        part.setCopyMaxBytes(0);
        part.open(false);
        for (std::size_t v = reader * V / readers; v < (reader + 1) * V / readers; ++v) {
          try {
            weights[v] = readFloatGrid(part, path, names[v], impl->metadata.layout,
                                       "the weights of cage vertex " + std::to_string(v), &checksumSeconds[reader]);
          } catch (...) {
            failures[v] = std::current_exception();
            break;
          }
        }
        part.close();
      }
    });
    for (const auto& f : failures)
      if (f) std::rethrow_exception(f);
    for (double t : checksumSeconds) impl->stats.secondsChecksum += t;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throwReadFailure(path, "not a readable OpenVDB file", e);
  }
  impl->stats.weightGrids = weights.size();
  impl->stats.secondsRead = seconds(start);
  const auto tableStart = std::chrono::steady_clock::now();
  buildSamples(path, impl->metadata, weights, *sdf, impl->samples, impl->stats);
  impl->stats.secondsTable = seconds(tableStart);
  if (options.keepGrids) {
    for (const auto& g : weights) {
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
    for (std::size_t v = 0; v < V; ++v)
      if (!names.count(weightGridName(v, V))) ++out.missingWeightGrids;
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
