// Deformation (runtime) with mean value weights, and the bind -> file -> deform path.
#include <gtest/gtest.h>

#include <cstdio>
#include <unistd.h>

#include "cagebake/bake/mean_value.h"
#include "cagebake/grids/weights_file.h"
#include "cagebake/runtime/deformer.h"
#include "test_cages.h"

namespace cagebake {
namespace {

BoundWeights bindMeanValue(const Cage& cage, const std::vector<Vec3>& points) {
  const std::vector<double> l = MeanValueCoordinates(cage).evaluate(points);
  BoundWeights w;
  w.method = WeightMethod::MeanValue;
  w.cageVertices = cage.vertices;
  w.cageTriangles = cage.triangles;
  w.cageFingerprint = cageFingerprint(cage);
  w.model.points = points;
  for (std::size_t p = 0; p < points.size(); ++p) {
    w.vertexWeights.appendDense(l.data() + p * cage.vertexCount(), cage.vertexCount());
    w.faceWeights.offsets.push_back(0);
  }
  w.pointFlags.assign(points.size(), 0);
  return w;
}

TEST(Deformer, RestPoseIsExactlyTheModelForMeanValue) {
  for (const auto& c : testing::allCages()) {
    const auto points = testing::samplePoints(c.cage, 100, true, 0.0, 21);
    const BoundWeights w = bindMeanValue(c.cage, points);
    std::vector<Vec3> out;
    Deformer(w).deform(c.cage.vertices, out);
    for (std::size_t p = 0; p < points.size(); ++p) EXPECT_EQ(out[p], points[p]);  // displacement form: exact
  }
}

TEST(Deformer, AffinePoseMovesMeanValuePointsAffinely) {
  // Linear precision and partition of unity make MVC deformation exact for affine maps.
  const Cage cage = makeCage(testing::lPrismMesh(), "l");
  const auto points = testing::samplePoints(cage, 100, true, 0.0, 22);
  const BoundWeights w = bindMeanValue(cage, points);
  auto affine = [](const Vec3& v) { return Vec3{2 * v.x + 0.3 * v.y, v.y - v.z, 0.5 * v.z + v.x} + Vec3{1, 2, 3}; };
  std::vector<Vec3> posed, out;
  for (const Vec3& v : cage.vertices) posed.push_back(affine(v));
  Deformer(w).deform(posed, out);
  for (std::size_t p = 0; p < points.size(); ++p) EXPECT_LE(norm(out[p] - affine(points[p])), 1e-10 * cage.diagonal);
}

TEST(WeightsFile, RoundTripIsExact) {
  const Cage cage = makeCage(testing::cubeMesh(), "cube");
  const BoundWeights w = bindMeanValue(cage, testing::samplePoints(cage, 50, true, 0.0, 23));
  char dir[] = "/tmp/cagebake-weights-XXXXXX";
  ASSERT_NE(mkdtemp(dir), nullptr);
  const std::string path = std::string(dir) + "/w.cbw";
  writeWeightsFile(path, w);
  const BoundWeights r = readWeightsFile(path);
  EXPECT_EQ(r.cageVertices, w.cageVertices);
  EXPECT_EQ(r.cageTriangles, w.cageTriangles);
  EXPECT_EQ(r.cageFingerprint, w.cageFingerprint);
  EXPECT_EQ(r.model.points, w.model.points);
  EXPECT_EQ(r.vertexWeights.values, w.vertexWeights.values);
  EXPECT_EQ(r.vertexWeights.columns, w.vertexWeights.columns);
  EXPECT_EQ(r.vertexWeights.offsets, w.vertexWeights.offsets);
  std::remove(path.c_str());
  rmdir(dir);
}

}  // namespace
}  // namespace cagebake
