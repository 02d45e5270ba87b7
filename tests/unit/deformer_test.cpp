// Deformation (runtime) with mean value weights, and the bind -> file -> deform path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <stdexcept>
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

TEST(Deformer, BuiltFromATemporaryOwnsItsWeights) {
  // The weights it was built from are gone (a temporary, then overwritten memory): the
  // Deformer must not refer to them. Under ASan a dangling reference is a use after free.
  const Cage cage = makeCage(testing::lPrismMesh(), "l");
  const auto points = testing::samplePoints(cage, 200, true, 0.0, 24);
  auto affine = [](const Vec3& v) { return Vec3{v.x - 0.2 * v.z, 1.5 * v.y, v.z + 0.1 * v.x} + Vec3{-1, 0, 2}; };
  std::vector<Vec3> posed;
  for (const Vec3& v : cage.vertices) posed.push_back(affine(v));
  const Deformer owning(bindMeanValue(cage, points));
  auto shared = std::make_shared<BoundWeights>(bindMeanValue(cage, points));
  const Deformer sharing{std::shared_ptr<const BoundWeights>(shared)};
  shared.reset();
  std::vector<BoundWeights> churn(8, bindMeanValue(cage, points));  // reuse the freed memory
  for (auto& w : churn) std::fill(w.vertexWeights.values.begin(), w.vertexWeights.values.end(), -7.0);
  for (const Deformer* d : {&owning, &sharing}) {
    std::vector<Vec3> out;
    d->deform(posed, out);
    ASSERT_EQ(out.size(), points.size());
    for (std::size_t p = 0; p < points.size(); ++p) EXPECT_LE(norm(out[p] - affine(points[p])), 1e-10 * cage.diagonal);
  }
}

TEST(Deformer, RefusesAPosedCageOfAnotherSize) {
  const Cage cage = makeCage(testing::cubeMesh(), "cube");
  const Deformer d(bindMeanValue(cage, testing::samplePoints(cage, 10, true, 0.0, 25)));
  std::vector<Vec3> posed(cage.vertices.begin(), cage.vertices.end() - 1), out;
  EXPECT_THROW(d.deform(posed, out), std::invalid_argument);
  EXPECT_THROW(Deformer(std::shared_ptr<const BoundWeights>()), std::invalid_argument);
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
