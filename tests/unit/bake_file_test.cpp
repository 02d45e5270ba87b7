// The .vdb a bake writes, read back with OpenVDB: the stored (float) grids keep the defining
// properties at every interior sample and under trilinear sampling; the metadata round-trips;
// files that are not cagebake bakes are refused with the documented codes.
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/tools/Interpolation.h>

#include <stdlib.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <new>
#include <stdexcept>
#include <string>

#include "cagebake/bake/bake_writer.h"
#include "cagebake/grids/bake_file_vdb.h"
#include "cagebake/grids/error.h"
#include "test_cages.h"

namespace cagebake {
namespace {

struct TempFile {
  std::string dir, path;
  explicit TempFile(const std::string& name) {
    char pattern[] = "/tmp/cagebake-bakefile-XXXXXX";
    dir = mkdtemp(pattern);
    path = dir + "/" + name;
  }
  ~TempFile() {
    std::remove(path.c_str());
    rmdir(dir.c_str());
  }
};

struct LoadedBake {
  BakeMetadata meta;
  std::vector<openvdb::FloatGrid::Ptr> weights;
  openvdb::FloatGrid::Ptr sdf;
};

LoadedBake load(const std::string& path) {
  LoadedBake b;
  openvdb::io::File file(path);
  file.open();
  b.meta = parseBakeMetadata(path, *file.getMetadata());
  for (std::size_t v = 0; v < b.meta.cageVertices.size(); ++v)
    b.weights.push_back(openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid(weightGridName(v, b.meta.cageVertices.size()))));
  b.sdf = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid(kSignedDistanceGridName));
  file.close();
  return b;
}

TEST(BakeFile, StoredGridsKeepTheDefiningProperties) {
  initializeOpenVdb();
  const Cage cage = makeCage(testing::blobMesh(11), "blob");
  TempFile f("blob.vdb");
  BakeWriteOptions o;
  o.bake.resolution = 32;
  o.toolVersion = "test";
  const BakeWriteResult written = writeHarmonicBake(cage, "blob", f.path, o);
  const LoadedBake b = load(f.path);

  // Metadata round trip: the cage itself, its fingerprint, the layout and the figures.
  EXPECT_EQ(b.meta.cageVertices.size(), cage.vertexCount());
  for (std::size_t v = 0; v < cage.vertexCount(); ++v) EXPECT_EQ(b.meta.cageVertices[v], cage.vertices[v]);
  EXPECT_EQ(b.meta.cageTriangles, cage.triangles);
  EXPECT_EQ(b.meta.cageFingerprint, cageFingerprint(cage));
  EXPECT_EQ(b.meta.layout.dims, written.bake.domain.dims);
  EXPECT_EQ(b.meta.layout.voxelSize, written.bake.domain.voxelSize);
  EXPECT_EQ(b.meta.maxUnityError, written.bake.stats.maxUnityError);
  EXPECT_EQ(b.meta.toolVersion, "test");
  EXPECT_NE(b.meta.statsJson.find("\"iterations_per_vertex\""), std::string::npos);
  ASSERT_TRUE(b.sdf);
  EXPECT_EQ(b.sdf->getGridClass(), openvdb::GRID_LEVEL_SET);
  // Checksums: every grid passes; one changed value fails.
  EXPECT_NO_THROW(checkGridChecksum(f.path, *b.sdf));
  for (const auto& g : b.weights) EXPECT_NO_THROW(checkGridChecksum(f.path, *g));
  {
    auto damaged = b.weights[3]->deepCopy();
    auto it = damaged->tree().beginValueOn();
    it.setValue(*it + 1e-6f);
    try {
      checkGridChecksum(f.path, *damaged);
      ADD_FAILURE() << "a changed value passed the checksum";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::DataError);
      EXPECT_NE(std::string(e.what()).find("fails its checksum"), std::string::npos) << e.what();
    }
  }

  // Every interior sample (cage.sdf < 0 there, by construction equal to the classification).
  std::int64_t interior = 0;
  double unity = 0, linear = 0, minW = 1;
  auto sdfAcc = b.sdf->getConstAccessor();
  std::vector<openvdb::FloatGrid::ConstAccessor> acc;
  for (const auto& g : b.weights) acc.push_back(g->getConstAccessor());
  const auto& d = b.meta.layout.dims;
  for (int k = 0; k < d[2]; ++k)
    for (int j = 0; j < d[1]; ++j)
      for (int i = 0; i < d[0]; ++i) {
        const openvdb::Coord c(i, j, k);
        if (!(sdfAcc.getValue(c) < 0)) continue;
        ++interior;
        double s = 0;
        Vec3 x;
        for (std::size_t v = 0; v < acc.size(); ++v) {
          const double w = acc[v].getValue(c);
          s += w;
          x += w * cage.vertices[v];
          minW = std::min(minW, w);
        }
        const Vec3 p = b.meta.layout.origin + b.meta.layout.voxelSize * Vec3(i, j, k);
        unity = std::max(unity, std::fabs(s - 1));
        linear = std::max(linear, norm(x - p) / cage.diagonal);
      }
  EXPECT_EQ(interior, written.bake.stats.unknowns + written.bake.stats.dirichletSamples);
  EXPECT_LE(unity, 1e-6);
  EXPECT_GE(minW, -1e-7);
  EXPECT_LE(linear, 1e-5);

  // Trilinear sampling at random points inside, also within a voxel of the surface.
  double pointUnity = 0, pointLinear = 0, pointLinearDeep = 0;
  for (const Vec3& p : testing::samplePoints(cage, 2000, true, 0.0, 5)) {
    const openvdb::Vec3d q((p.x - b.meta.layout.origin.x) / b.meta.layout.voxelSize,
                           (p.y - b.meta.layout.origin.y) / b.meta.layout.voxelSize,
                           (p.z - b.meta.layout.origin.z) / b.meta.layout.voxelSize);
    double s = 0;
    Vec3 x;
    for (std::size_t v = 0; v < acc.size(); ++v) {
      const double w = openvdb::tools::BoxSampler::sample(acc[v], q);
      s += w;
      x += w * cage.vertices[v];
    }
    const double e = norm(x - p) / cage.diagonal;
    pointUnity = std::max(pointUnity, std::fabs(s - 1));
    pointLinear = std::max(pointLinear, e);
    if (testing::distanceToSurface(cage, p) > b.meta.layout.voxelSize) pointLinearDeep = std::max(pointLinearDeep, e);
  }
  std::printf("blob @32 stored: samples unity %.2e linear %.2e min %.2e; points unity %.2e linear %.2e (deep %.2e)\n", unity,
              linear, minW, pointUnity, pointLinear, pointLinearDeep);
  EXPECT_LE(pointUnity, 1e-6);
  EXPECT_LE(pointLinear, 1e-4);
  EXPECT_LE(pointLinearDeep, 1e-5);
}

// A solve stopped far above the accuracy the file promises (residual target 1e-2 for weights
// asked to 1e-6) fails the a-posteriori check: exit code CheckFailed, no file; with allowInexact
// it is written and the message says why.
TEST(BakeFile, WeightsMissingTheirAccuracyAreNotWritten) {
  initializeOpenVdb();
  const Cage cage = makeCage(testing::blobMesh(11), "blob");
  TempFile f("loose.vdb");
  BakeWriteOptions o;
  o.bake.resolution = 24;
  o.bake.residualFactor = 1e4;  // stops each vertex at a relative residual of 1e-2
  try {
    writeHarmonicBake(cage, "blob", f.path, o);
    ADD_FAILURE() << "a bake missing its accuracy was written";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::CheckFailed);
    EXPECT_NE(std::string(e.what()).find("miss their accuracy check"), std::string::npos) << e.what();
  }
  EXPECT_NE(access(f.path.c_str(), F_OK), 0) << "a file was left behind";

  o.allowInexact = true;
  const BakeWriteResult written = writeHarmonicBake(cage, "blob", f.path, o);
  EXPECT_GT(written.bake.stats.maxUnityError, 1e-6);
  EXPECT_NE(written.inexactMessage.find("miss their accuracy check"), std::string::npos) << written.inexactMessage;
  EXPECT_EQ(access(f.path.c_str(), F_OK), 0);

  // The default target passes with a wide margin (1.8e-8 measured here).
  o.allowInexact = false;
  o.bake.residualFactor = BakeWriteOptions{}.bake.residualFactor;
  const BakeWriteResult strict = writeHarmonicBake(cage, "blob", f.path, o);
  EXPECT_LT(strict.bake.stats.maxUnityError, 1e-7);
  EXPECT_TRUE(strict.inexactMessage.empty());
}

TEST(BakeFile, RefusesFilesThatAreNotBakes) {
  initializeOpenVdb();
  TempFile plain("plain.vdb");
  {
    auto g = openvdb::FloatGrid::create();
    g->setName("density");
    openvdb::io::File file(plain.path);
    file.write({g});
    file.close();
  }
  try {
    readBakeMetadata(plain.path);
    FAIL() << "accepted a .vdb without cagebake metadata";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::DataError);
    EXPECT_NE(std::string(e.what()).find("without cagebake metadata"), std::string::npos) << e.what();
  }
  TempFile garbage("garbage.vdb");
  std::ofstream(garbage.path) << "not a vdb file at all";
  try {
    readBakeMetadata(garbage.path);
    FAIL() << "accepted garbage";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::DataError);
  }
  try {
    readBakeMetadata(garbage.dir + "/missing.vdb");
    FAIL() << "accepted a missing file";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::NoInput);
  }
}

// OpenVDB's exception texts go into one-line messages: raw bytes escaped, length bounded, and a
// bad_alloc (a damaged length field) said in words.
TEST(BakeFile, ReadFailuresAreDescribedOnOneShortLine) {
  const std::string raw = "KeyError: Map " + std::string(100000, ' ') + "\n\x01\xff is not registered";
  const std::string text = describeReadFailure(std::runtime_error(raw));
  EXPECT_LE(text.size(), 210u);
  EXPECT_EQ(text.find('\n'), std::string::npos);
  EXPECT_EQ(text.rfind("...") + 3, text.size()) << text;  // cut, and says so
  EXPECT_EQ(describeReadFailure(std::runtime_error("a\nb\x01")), "a\\x0ab\\x01");
  EXPECT_NE(describeReadFailure(std::bad_alloc()).find("allocation failed"), std::string::npos);
}

}  // namespace
}  // namespace cagebake
