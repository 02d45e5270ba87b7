// The verify library (verify/): checks over a bake's table, trilinear sampling, the golden
// comparison, slices and pictures. Tables are built here by hand (a BakeGridTable is plain
// data): "bakes" whose weights are known exactly (trilinear coordinates of the cube, mean value
// coordinates of the L prism), so every figure has an exact expected value.
#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>

#include "cagebake/bake/mean_value.h"
#include "cagebake/grids/error.h"
#include "cagebake/verify/bake_checks.h"
#include "cagebake/verify/bake_report.h"
#include "cagebake/verify/png_image.h"
#include "test_cages.h"

namespace cagebake {
namespace {

using Weights = std::function<void(const Vec3& x, double* w)>;

// A table over `cage` with n voxels along the longest side, `margin` samples around the box
// (the origin moved out by `originShift` voxels more): interior samples by winding number,
// rows for every sample within 2 of one, weights from `weights` at the sample.
BakeGridTable syntheticTable(const Cage& cage, int n, const Weights& weights, int margin = 3, double originShift = 0.0) {
  BakeGridTable t;
  t.path = "synthetic.vdb";
  const std::size_t V = cage.vertexCount();
  t.vertexCount = V;
  BakeMetadata& m = t.metadata;
  m.cageVertices = cage.vertices;
  m.cageTriangles = cage.triangles;
  m.cageFingerprint = cageFingerprint(cage);
  const Vec3 extent = cage.boundsMax - cage.boundsMin;
  const double h = std::max(extent.x, std::max(extent.y, extent.z)) / n;
  m.layout.resolution = n;
  m.layout.margin = margin;
  m.layout.voxelSize = h;
  m.layout.origin = cage.boundsMin - Vec3{(margin + originShift) * h, (margin + originShift) * h, (margin + originShift) * h};
  for (int a = 0; a < 3; ++a) m.layout.dims[std::size_t(a)] = int(std::ceil(extent[a] / h)) + 2 * margin + 1;
  m.residualTarget = 1e-8;
  m.maxResidual = 5e-9;
  std::string stats = "{\"residual_per_vertex\":[";
  for (std::size_t v = 0; v < V; ++v) stats += std::string(v ? "," : "") + "4e-9";
  m.statsJson = stats + "]}";
  const auto& d = m.layout.dims;
  const std::size_t samples = std::size_t(d[0]) * d[1] * d[2];
  std::vector<std::uint8_t> inside(samples, 0), valued(samples, 0);
  for (int k = 0; k < d[2]; ++k)
    for (int j = 0; j < d[1]; ++j)
      for (int i = 0; i < d[0]; ++i)
        if (insideCage(cage, t.position(t.flatIndex(i, j, k)))) inside[std::size_t(t.flatIndex(i, j, k))] = 1;
  for (int k = 0; k < d[2]; ++k)
    for (int j = 0; j < d[1]; ++j)
      for (int i = 0; i < d[0]; ++i) {
        if (!inside[std::size_t(t.flatIndex(i, j, k))]) continue;
        for (int c = -2; c <= 2; ++c)
          for (int b = -2; b <= 2; ++b)
            for (int a = -2; a <= 2; ++a)
              if (i + a >= 0 && j + b >= 0 && k + c >= 0 && i + a < d[0] && j + b < d[1] && k + c < d[2])
                valued[std::size_t(t.flatIndex(i + a, j + b, k + c))] = 1;
      }
  t.rowOfSample.assign(samples, -1);
  std::vector<double> w(V);
  for (std::size_t s = 0; s < samples; ++s) {
    if (!valued[s]) continue;
    t.rowOfSample[s] = std::int32_t(t.rowSample.size());
    t.rowSample.push_back(std::int64_t(s));
    t.rowInside.push_back(inside[s]);
    t.insideSamples += inside[s];
    weights(t.position(std::int64_t(s)), w.data());
    for (double x : w) t.weights.push_back(float(x));
  }
  t.activeVoxels.assign(V, t.rowSample.size());
  return t;
}

// Trilinear coordinates of the unit cube (its harmonic coordinates), vertex order of cubeMesh().
void cubeWeights(const Vec3& x, double* w, const Cage& cube) {
  for (std::size_t v = 0; v < 8; ++v) {
    const Vec3& c = cube.vertices[v];
    w[v] = (c.x > 0.5 ? x.x : 1 - x.x) * (c.y > 0.5 ? x.y : 1 - x.y) * (c.z > 0.5 ? x.z : 1 - x.z);
  }
}

Cage cube() { return makeCage(testing::cubeMesh(), "cube"); }

TEST(VerifyChecks, ExactWeightsPassEveryCheck) {
  const Cage c = cube();
  const BakeGridTable t = syntheticTable(c, 8, [&](const Vec3& x, double* w) { cubeWeights(x, w, c); });
  const SampleFigures s = measureSamples(t, c);
  EXPECT_GT(s.interiorSamples, 6u * 6 * 6);
  EXPECT_EQ(s.linearErrors.size(), s.interiorSamples);
  EXPECT_LE(s.maxUnityError, 2e-7);   // float storage only
  EXPECT_LE(s.maxLinearError, 1e-7);
  EXPECT_GE(s.minWeight, 0.0);
  for (const BakeCheck& check : sampleChecks(t, s, BakeThresholds{})) EXPECT_TRUE(check.passed) << check.failureText();
  for (const BakeCheck& check : residualChecks(measureResiduals(t, -1.0))) EXPECT_TRUE(check.passed) << check.failureText();
}

TEST(VerifyChecks, OneChangedValueIsFoundAtItsSample) {
  const Cage c = cube();
  BakeGridTable t = syntheticTable(c, 8, [&](const Vec3& x, double* w) { cubeWeights(x, w, c); });
  const std::int64_t sample = t.flatIndex(5, 6, 7);
  const std::int64_t row = t.rowOfSample[std::size_t(sample)];
  ASSERT_GE(row, 0);
  ASSERT_TRUE(t.rowInside[std::size_t(row)]);
  t.weights[std::size_t(row) * 8 + 3] += 0.25f;
  const SampleFigures s = measureSamples(t, c);
  EXPECT_EQ(s.worstUnitySample, sample);
  EXPECT_NEAR(s.maxUnityError, 0.25, 1e-6);
  const auto checks = sampleChecks(t, s, BakeThresholds{});
  ASSERT_FALSE(checks[1].passed);
  EXPECT_EQ(checks[1].key, "partition_of_unity");
  EXPECT_EQ(checks[1].failureText(), "partition of unity: max |sum w - 1| = 2.500e-01 at sample (5, 6, 7) exceeds 1.000e-06");
}

TEST(VerifyChecks, ResidualsComeFromTheMetadata) {
  const Cage c = cube();
  BakeGridTable t = syntheticTable(c, 4, [&](const Vec3& x, double* w) { cubeWeights(x, w, c); });
  t.metadata.statsJson = "{\"residual_per_vertex\":[1e-9,1e-9,3e-7,1e-9,1e-9,1e-9,1e-9,2e-8]}";
  const ResidualFigures r = measureResiduals(t, -1.0);
  EXPECT_EQ(r.unconverged, (std::vector<std::size_t>{2, 7}));
  const auto checks = residualChecks(r);
  EXPECT_TRUE(checks[0].passed);  // max_residual in the metadata: 5e-9
  EXPECT_FALSE(checks[1].passed);
  EXPECT_NE(checks[1].failureText().find("(vertex 2: 3.000e-07, 7: 2.000e-08)"), std::string::npos) << checks[1].failureText();
  EXPECT_TRUE(measureResiduals(t, 1e-6).unconverged.empty());
  t.metadata.statsJson = "{}";
  EXPECT_FALSE(residualChecks(measureResiduals(t, -1.0))[1].passed) << "no per-vertex residuals: not shown to converge";
}

TEST(VerifyChecks, TrilinearSamplingReproducesTrilinearWeights) {
  const Cage c = cube();
  const BakeGridTable t = syntheticTable(c, 8, [&](const Vec3& x, double* w) { cubeWeights(x, w, c); });
  std::mt19937 random(7);
  std::vector<double> raw, normalised, exact(8);
  for (int k = 0; k < 200; ++k) {
    const Vec3 x{double(random()) / 4294967296.0, double(random()) / 4294967296.0, double(random()) / 4294967296.0};
    ASSERT_EQ(trilinearWeights(t, x, raw, normalised), 8);
    cubeWeights(x, exact.data(), c);
    for (int v = 0; v < 8; ++v) EXPECT_NEAR(normalised[std::size_t(v)], exact[std::size_t(v)], 2e-7);
  }
  EXPECT_EQ(trilinearWeights(t, Vec3{50, 50, 50}, raw, normalised), 0);
}

TEST(VerifyChecks, ModelPointsOutsideTheCageAreCounted) {
  const Cage c = cube();
  const BakeGridTable t = syntheticTable(c, 8, [&](const Vec3& x, double* w) { cubeWeights(x, w, c); });
  const ModelFigures m = measureModel(t, c, "m.xyz", {{0.5, 0.5, 0.5}, {2, 0.5, 0.5}, {0.2, 0.3, 0.9}, {0.5, -1, 0.5}});
  EXPECT_EQ(m.outside, 2u);
  EXPECT_EQ(m.withoutData, 0u);
  EXPECT_EQ(m.firstUncovered, 1u);
  EXPECT_DOUBLE_EQ(m.outsideFraction, 0.5);
  EXPECT_LE(m.maxLinearError, 1e-7);
  const auto checks = modelChecks(m, BakeThresholds{});
  EXPECT_FALSE(checks[0].passed);
  EXPECT_TRUE(checks[1].passed);
}

TEST(VerifyChecks, InsideCageByWindingNumber) {
  const Cage l = makeCage(testing::lPrismMesh(), "l");
  EXPECT_TRUE(insideCage(l, {0.5, 0.5, 0.4}));
  EXPECT_TRUE(insideCage(l, {0.5, 1.5, 0.4}));
  EXPECT_FALSE(insideCage(l, {1.5, 1.5, 0.4}));  // the notch
  EXPECT_FALSE(insideCage(l, {0.5, 0.5, 0.9}));
}

TEST(VerifyChecks, GoldenWithAnotherLayoutAgreesOnExactWeights) {
  const Cage c = cube();
  const Weights exact = [&](const Vec3& x, double* w) { cubeWeights(x, w, c); };
  const BakeGridTable a = syntheticTable(c, 8, exact), b = syntheticTable(c, 11, exact, 3, 0.37);
  const GoldenFigures g = compareWithGolden(a, b, c);
  EXPECT_FALSE(g.sameLayout);
  EXPECT_EQ(g.commonSamples, a.insideSamples);
  EXPECT_EQ(g.poses, kGoldenPoses);
  EXPECT_LE(g.maxWeightDifference, 3e-7);  // trilinear is exact for trilinear data; float storage
  EXPECT_LE(g.maxDeformationDifference, 1e-7);
  for (const BakeCheck& check : goldenChecks(a, g, BakeThresholds{})) EXPECT_TRUE(check.passed) << check.failureText();
  const GoldenFigures same = compareWithGolden(a, a, c);
  EXPECT_TRUE(same.sameLayout);
  EXPECT_EQ(same.maxWeightDifference, 0.0);
  // A golden with one vertex's weights scaled: found, at that vertex.
  BakeGridTable scaled = b;
  for (std::int64_t r = 0; r < scaled.rows(); ++r) scaled.weights[std::size_t(r) * 8 + 6] *= 1.1f;
  const GoldenFigures d = compareWithGolden(a, scaled, c);
  EXPECT_EQ(d.worstVertex, 6u);
  EXPECT_GT(d.maxWeightDifference, 0.01);  // 1.1 w / (1 + 0.1 w) - w after normalising: 0.024
  EXPECT_GT(d.maxDeformationDifference, 1e-3);
}

TEST(VerifyChecks, GoldenOfAnotherCageIsRefused) {
  const Cage c = cube();
  const Weights exact = [&](const Vec3& x, double* w) { cubeWeights(x, w, c); };
  const BakeGridTable a = syntheticTable(c, 6, exact);
  BakeGridTable other = a;
  other.path = "other.vdb";
  other.metadata.cageFingerprint = "0123456789abcdef";
  try {
    compareWithGolden(a, other, c);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::DataError);
    EXPECT_EQ(e.file(), "other.vdb");
    EXPECT_NE(std::string(e.what()).find("another cage"), std::string::npos);
  }
}

TEST(VerifyChecks, TestPosesAreDeterministicSmoothAndDistinct) {
  const Cage c = makeCage(testing::icosphereMesh(1), "ico");
  const auto a = testPoseDisplacement(c, 0), b = testPoseDisplacement(c, 0), other = testPoseDisplacement(c, 1);
  ASSERT_EQ(a.size(), c.vertexCount());
  double largest = 0.0, change = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i], b[i]);
    largest = std::max(largest, norm(a[i]));
    change = std::max(change, norm(a[i] - other[i]));
  }
  EXPECT_LE(largest, 0.1 * std::sqrt(3.0) * c.diagonal);
  EXPECT_GT(largest, 0.01 * c.diagonal);
  EXPECT_GT(change, 0.01 * c.diagonal);
  // Smooth: neighbouring vertices move alike (|grad| <= 0.1 * 2 pi * 1.5 * sqrt(3) per unit of diagonal).
  for (const Edge& e : c.edges)
    EXPECT_LE(norm(a[e[0]] - a[e[1]]), 1.7 * norm(c.vertices[e[0]] - c.vertices[e[1]]));
}

TEST(VerifyReport, CubeSliceShowsTheFaceOutline) {
  const Cage c = cube();
  const BakeGridTable t = syntheticTable(c, 8, [&](const Vec3& x, double* w) { cubeWeights(x, w, c); });
  std::size_t corner = 0;  // the vertex (1, 1, 1), on a sample plane along every axis
  while (c.vertices[corner] != Vec3{1, 1, 1}) ++corner;
  const WeightSlice s = makeWeightSlice(t, c, corner);
  // The planes through it (faces) have no interior sample, the ones beyond it nothing: the plane
  // a voxel inside, along the first axis (all three hold as many values).
  EXPECT_EQ(s.axis, 0);
  EXPECT_DOUBLE_EQ(s.position, 0.875);
  EXPECT_EQ(s.width, t.layout().dims[1]);
  EXPECT_GE(s.storedInPlane, 7u * 7u);  // plus samples on the faces y = 1, z = 1 that rounding puts inside
  EXPECT_LE(s.storedInPlane, 8u * 8u);
  // The section of the cube there: the square [3, 11]^2 in sample units, perimeter 4 x 8.
  double length = 0.0;
  for (const auto& g : s.segments) {
    length += std::hypot(g[2] - g[0], g[3] - g[1]);
    for (double u : g) EXPECT_TRUE(std::abs(u - 3.0) < 1e-9 || std::abs(u - 11.0) < 1e-9 || (u > 3 && u < 11)) << u;
    EXPECT_TRUE(std::abs(g[0] - g[2]) < 1e-9 || std::abs(g[1] - g[3]) < 1e-9) << "axis-aligned edges only";
  }
  EXPECT_NEAR(length, 32.0, 1e-9);
}

TEST(VerifyReport, LPrismSliceComparesTheBakeWithMeanValueCoordinates) {
  const Cage l = makeCage(testing::lPrismMesh(), "l");
  const MeanValueCoordinates mvc(l);
  MeanValueCoordinates::Workspace ws(l);
  // A "bake" holding the mean value coordinates themselves: the two pictures must agree.
  const BakeGridTable t = syntheticTable(l, 16, [&](const Vec3& x, double* w) { mvc.evaluate(x, w, ws); });
  double mostNegative = 0.0;
  for (std::size_t v = 0; v < l.vertexCount(); ++v) {
    const WeightSlice s = makeWeightSlice(t, l, v);
    std::size_t inside = 0;
    for (std::size_t k = 0; k < s.inside.size(); ++k) {
      if (!s.inside[k]) continue;
      ++inside;
      EXPECT_NEAR(s.bake[k], s.mvc[k], 1e-6);
    }
    EXPECT_GT(inside, 20u);
    EXPECT_FALSE(s.segments.empty());
    mostNegative = std::min(mostNegative, s.mvcMin);
  }
  EXPECT_LT(mostNegative, -1e-3) << "mean value coordinates go negative in the L prism";
  // Negative values get another hue: red dominates; [0, 1] never is red-dominant.
  const Rgb neg = weightColour(mostNegative, 0.01, 1e-7);
  EXPECT_GT(neg[0], neg[1] + 50);
  EXPECT_GT(neg[0], neg[2] + 50);
  for (double w : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    const Rgb c = weightColour(w, 0.01, 1e-7);
    EXPECT_FALSE(c[0] > c[1] + 50 && c[0] > c[2] + 50) << w;
  }
  EXPECT_EQ(weightColour(-1e-8, 0.01, 1e-7), weightColour(0.0, 0.01, 1e-7)) << "inside the dead zone: drawn as 0";
}

TEST(VerifyReport, LargestSupportComesFirst) {
  const Cage c = cube();
  // Vertex 5 everywhere, the others nowhere (not a partition of unity; support only).
  const BakeGridTable t = syntheticTable(c, 4, [](const Vec3&, double* w) {
    for (int v = 0; v < 8; ++v) w[v] = v == 5 ? 1.0 : 0.0;
  });
  BakeGridTable u = t;  // vertex 2 on half of the samples
  for (std::int64_t r = 0; r < u.rows(); ++r)
    if (u.position(u.rowSample[std::size_t(r)]).x < 0.5) u.weights[std::size_t(r) * 8 + 2] = 0.01f;
  EXPECT_EQ(largestSupportVertices(u, 3), (std::vector<std::size_t>{5, 2, 0}));
  EXPECT_EQ(largestSupportVertices(t, 2), (std::vector<std::size_t>{5, 0}));
}

TEST(VerifyReport, PngRoundTripsThroughLibpng) {
  RgbImage img(37, 21, {10, 20, 30});
  img.set(0, 0, {255, 0, 0});
  img.set(36, 20, {0, 255, 7});
  img.line(2, 2, 30, 18, {1, 2, 3}, 2.0);
  img.text(3, 3, "1e-5", {200, 100, 0}, 2);
  const std::string path = ::testing::TempDir() + "/verify_png_test.png";
  writePng(path, img);
  png_image read{};
  read.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_file(&read, path.c_str())) << read.message;
  read.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> pixels(PNG_IMAGE_SIZE(read));
  ASSERT_TRUE(png_image_finish_read(&read, nullptr, pixels.data(), 0, nullptr)) << read.message;
  EXPECT_EQ(read.width, 37u);
  EXPECT_EQ(read.height, 21u);
  EXPECT_EQ(pixels, img.pixels);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace cagebake
