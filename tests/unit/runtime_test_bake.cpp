// Bakes for the runtime tests (runtime_test_bake.h).
#include "runtime_test_bake.h"

#include <openvdb/io/File.h>
#include <openvdb/tools/Interpolation.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "cagebake/bake/bake_writer.h"
#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/runtime/harmonic_bake_file_vdb.h"

namespace cagebake::testing {
namespace {

struct TempDir {
  std::string path;
  TempDir() {
    char tmpl[] = "/tmp/cagebake-runtime-test-XXXXXX";
    if (!mkdtemp(tmpl)) throw std::runtime_error("mkdtemp failed");
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

BakeWriteResult bake(const Cage& cage, int resolution, const std::string& path) {
  BakeWriteOptions options;
  options.bake.resolution = resolution;
  options.toolVersion = "test";
  return writeHarmonicBake(cage, "cage", path, options);
}

}  // namespace

const std::string& testTempDir() {
  static TempDir dir;
  return dir.path;
}

std::string writeTestBake(const Cage& cage, int resolution, const std::string& path) {
  bake(cage, resolution, path);
  return path;
}

std::string writeDamagedBake(const Cage& cage, int resolution, const std::string& path, BakeDamage damage) {
  const BakeWriteResult written = bake(cage, resolution, path);
  initializeOpenVdb();
  openvdb::GridPtrVec grids;
  openvdb::MetaMap::Ptr meta;
  {
    openvdb::io::File file(path);
    file.setCopyMaxBytes(0);
    file.open(false);
    grids = *file.getGrids();
    meta = file.getMetadata();
    file.close();
  }
  const auto index = [&](const std::string& name) {
    for (std::size_t k = 0; k < grids.size(); ++k)
      if (grids[k]->getName() == name) return k;
    throw std::runtime_error("no grid " + name);
  };
  const std::size_t V = cage.vertexCount();
  const auto weight = [&](std::size_t v) { return index(weightGridName(v, V)); };
  auto floatGrid = [&](std::size_t k) { return openvdb::gridPtrCast<openvdb::FloatGrid>(grids[k]); };
  switch (damage) {
    case BakeDamage::NoMetadata:
      meta = std::make_shared<openvdb::MetaMap>();
      break;
    case BakeDamage::MissingWeightGrid:
      grids.erase(grids.begin() + std::ptrdiff_t(weight(3)));
      break;
    case BakeDamage::DoubleWeightGrid: {
      auto replacement = openvdb::DoubleGrid::create(0.0);
      replacement->setName(grids[weight(2)]->getName());
      replacement->setTransform(grids[weight(2)]->transform().copy());
      grids[weight(2)] = replacement;
      break;
    }
    case BakeDamage::ShiftedTransform: {
      auto xf = grids[weight(1)]->transform().copy();
      xf->postTranslate(openvdb::Vec3d(0.5 * written.metadata.layout.voxelSize, 0.0, 0.0));
      grids[weight(1)]->setTransform(xf);
      break;
    }
    case BakeDamage::ExtraGrid: {
      auto extra = openvdb::FloatGrid::create(0.0f);
      extra->setName("notes");
      grids.push_back(extra);
      break;
    }
    case BakeDamage::InsideWithoutWeights:
    case BakeDamage::FlippedValue: {
      const auto& valued = written.bake.valued;
      std::size_t n = 0;
      while (valued.kind[n] == harmonic::ValuedKind::Band) ++n;
      const auto& d = written.metadata.layout.dims;
      const std::int64_t f = valued.samples[n];
      const openvdb::Coord c(int(f % d[0]), int((f / d[0]) % d[1]), int(f / (std::int64_t(d[0]) * d[1])));
      if (damage == BakeDamage::FlippedValue) {
        auto g = floatGrid(weight(4));
        g->tree().setValue(c, g->tree().getValue(c) + 0.125f);  // checksum left as it was
        break;
      }
      for (std::size_t v = 0; v < V; ++v) {
        floatGrid(weight(v))->tree().setValueOff(c, 0.0f);
        setGridChecksum(*floatGrid(weight(v)));
      }
      break;
    }
  }
  // Without the table section (io::File writes none): an older bake's layout, so that each
  // defect is met where it lies, in the grids.
  meta->removeMeta("cagebake.table");
  openvdb::io::File out(path);
  out.write(grids, *meta);
  out.close();
  return path;
}

const TestBake& testBake(const std::string& name, const TriangleMesh& mesh, int resolution) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<TestBake>> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  const std::string key = name + "-" + std::to_string(resolution);
  auto& slot = cache[key];
  if (slot) return *slot;
  Cage cage = makeCage(mesh, name);
  const std::string path = testTempDir() + "/" + key + ".vdb";
  const BakeWriteResult written = bake(cage, resolution, path);
  HarmonicBakeFile::OpenOptions options;
  options.keepGrids = true;
  slot = std::unique_ptr<TestBake>(
      new TestBake{path, std::move(cage), HarmonicBakeFile::open(path, options), written.bake.valued.samples, {}});
  slot->band.resize(slot->valued.size());
  for (std::size_t i = 0; i < slot->valued.size(); ++i)
    slot->band[i] = written.bake.valued.kind[i] == harmonic::ValuedKind::Band;
  return *slot;
}

float storedWeight(const TestBake& bake, std::size_t vertex, int i, int j, int k) {
  return bakeWeightGrids(bake.file)[vertex]->tree().getValue(openvdb::Coord(i, j, k));
}

double vdbSignedDistance(const TestBake& bake, const Vec3& x) {
  const auto grid = bakeSignedDistanceGrid(bake.file);
  openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(*grid);
  return sampler.wsSample(openvdb::Vec3d(x.x, x.y, x.z));
}

ExitCode openError(const std::string& path, std::string* message) {
  try {
    HarmonicBakeFile::open(path);
  } catch (const Error& e) {
    *message = e.what();
    return e.code();
  }
  return ExitCode::Success;
}

}  // namespace cagebake::testing
