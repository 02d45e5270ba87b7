// Locale independence (docs/formats.md "Numbers as text"): with a German locale set by the host
// process, both the C one (setlocale: printf, strtod) and the C++ global one (std::locale::global:
// iostreams), every reader and writer gives the same results and the same bytes as under "C".
#include <gtest/gtest.h>

#include <clocale>
#include <cstdio>
#include <fstream>
#include <functional>
#include <locale>
#include <sstream>
#include <string>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/number_text.h"
#include "cagebake/grids/weights_file.h"
#include "cagebake/runtime/harmonic_bake_file.h"
#include "runtime_test_bake.h"
#include "test_cages.h"

namespace cagebake {
namespace {

constexpr const char* kGerman = "de_DE.UTF-8";

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs `f` with the German locale as the process's C and C++ locale, then restores "C".
// False (and the test skips with a message) when the locale is not installed.
bool underGerman(const std::function<void()>& f) {
  if (!std::setlocale(LC_ALL, kGerman)) return false;
  try {
    std::locale::global(std::locale(kGerman));
  } catch (const std::exception&) {
    std::setlocale(LC_ALL, "C");
    return false;
  }
  // The locale must really change how the C library and iostreams write numbers, or this
  // test would prove nothing.
  char buf[16];
  std::snprintf(buf, sizeof buf, "%.1f", 1.5);
  std::ostringstream s;
  s << 1.5 << ' ' << 1234567;
  const bool effective = std::string(buf) == "1,5" && s.str() == "1,5 1.234.567";
  try {
    if (effective) f();
  } catch (...) {
    std::locale::global(std::locale::classic());
    std::setlocale(LC_ALL, "C");
    throw;
  }
  std::locale::global(std::locale::classic());
  std::setlocale(LC_ALL, "C");
  EXPECT_TRUE(effective) << "de_DE.UTF-8 is installed but did not change number formatting: " << buf << " / " << s.str();
  return true;
}

#define REQUIRE_GERMAN(body)                                                                                    \
  if (!underGerman([&] { body; }))                                                                             \
  GTEST_SKIP() << "locale " << kGerman << " is not installed (scripts/setup.sh generates it with localedef); " \
               << "the locale-independence test did not run"

// A polygon model whose coordinates need all 17 digits, plus ones with exponents.
PolygonMesh decimalModel() {
  PolygonMesh m;
  m.points = {{0.1, 0.3, 0.7}, {0.3, 0.7, 0.1}, {0.7, 0.1, 0.3}, {0.7, 0.3, 0.1}, {1e-300, 1234567.25, -2.5e17}};
  m.faceIndices = {0, 1, 2, 1, 3, 4, 2};
  m.faceOffsets = {0, 3, 7};
  return m;
}

TEST(Locale, NumberTextIgnoresTheProcessLocale) {
  std::string c, german;
  double parsedC = 0, parsedGerman = 0;
  c = formatDouble(0.1, 17) + " " + formatDouble(1234567.0, 6) + " " + formatScientific(1.5e-3, 2);
  ASSERT_TRUE(parseDouble("1.5e-3", parsedC));
  REQUIRE_GERMAN({
    german = formatDouble(0.1, 17) + " " + formatDouble(1234567.0, 6) + " " + formatScientific(1.5e-3, 2);
    EXPECT_TRUE(parseDouble("1.5e-3", parsedGerman));
    double x = 0;
    EXPECT_FALSE(parseDouble("1,5", x)) << "a German decimal comma is not a number in any cagebake file";
  });
  EXPECT_EQ(c, "0.10000000000000001 1.23457e+06 1.50e-03");
  EXPECT_EQ(german, c);
  EXPECT_EQ(parsedGerman, parsedC);
}

TEST(Locale, MeshFilesReadAndWriteTheSameBytes) {
  const std::string dir = testing::testTempDir();
  const PolygonMesh model = decimalModel();
  for (const char* ext : {"obj", "off", "xyz", "ply"}) {
    SCOPED_TRACE(ext);
    const std::string c = dir + "/locale_c." + ext, german = dir + "/locale_de." + ext;
    writeMesh(c, model);
    PolygonMesh readC = readMesh(c), readGerman;
    REQUIRE_GERMAN({
      writeMesh(german, model);
      readGerman = readMesh(c);
    });
    EXPECT_EQ(slurp(german), slurp(c));
    ASSERT_EQ(readGerman.points.size(), readC.points.size());
    for (std::size_t i = 0; i < readC.points.size(); ++i) {
      EXPECT_EQ(readGerman.points[i].x, readC.points[i].x);
      EXPECT_EQ(readGerman.points[i].y, readC.points[i].y);
      EXPECT_EQ(readGerman.points[i].z, readC.points[i].z);
    }
    EXPECT_EQ(readGerman.faceIndices, readC.faceIndices);
  }
}

TEST(Locale, WeightsFilesAndCsvWriteTheSameBytes) {
  const std::string dir = testing::testTempDir();
  BoundWeights w;
  w.method = WeightMethod::Green;
  const TriangleMesh cube = testing::cubeMesh();
  w.cageVertices = cube.points;
  w.cageTriangles = cube.triangles;
  w.cageFingerprint = cageFingerprint(w.cageVertices, w.cageTriangles);
  w.model = decimalModel();
  for (std::size_t p = 0; p < w.model.points.size(); ++p) {
    std::vector<double> row(cube.points.size(), 0.0), psi(cube.triangles.size(), 0.0);
    for (std::size_t i = 0; i < row.size(); ++i) row[i] = 0.1 * double(i + 1) / double(p + 3) + 1e-20 * double(i);
    for (std::size_t j = 0; j < psi.size(); ++j) psi[j] = -1234.5678 / double(j + p + 1);
    w.vertexWeights.appendDense(row.data(), row.size());
    w.faceWeights.appendDense(psi.data(), psi.size());
    w.pointFlags.push_back(1);
  }
  writeWeightsCsv(dir + "/locale_c.csv", w);
  writeWeightsFile(dir + "/locale_c.cbw", w);
  BoundWeights readGerman;
  REQUIRE_GERMAN({
    writeWeightsCsv(dir + "/locale_de.csv", w);
    writeWeightsFile(dir + "/locale_de.cbw", w);
    readGerman = readWeightsFile(dir + "/locale_c.cbw");
  });
  const std::string csv = slurp(dir + "/locale_c.csv");
  EXPECT_EQ(slurp(dir + "/locale_de.csv"), csv);
  EXPECT_EQ(slurp(dir + "/locale_de.cbw"), slurp(dir + "/locale_c.cbw"));
  EXPECT_EQ(readGerman.vertexWeights.values, w.vertexWeights.values);
  EXPECT_EQ(csv.find(';'), std::string::npos);
  EXPECT_NE(csv.find("w0,w1,w2,w3,w4,w5,w6,w7,psi0"), std::string::npos);
}

TEST(Locale, BakesWriteTheSameBytesAndTheirMetadataReads) {
  const std::string dir = testing::testTempDir();
  const Cage cage = makeCage(testing::cubeMesh(), "cube");
  testing::writeTestBake(cage, 12, dir + "/locale_c.vdb");
  const BakeMetadata c = readHarmonicBakeMetadata(dir + "/locale_c.vdb");
  BakeMetadata german;
  REQUIRE_GERMAN({
    testing::writeTestBake(cage, 12, dir + "/locale_de.vdb");
    german = readHarmonicBakeMetadata(dir + "/locale_c.vdb");
  });
  EXPECT_EQ(slurp(dir + "/locale_de.vdb"), slurp(dir + "/locale_c.vdb"));
  ASSERT_EQ(german.cageVertices.size(), c.cageVertices.size());
  for (std::size_t i = 0; i < c.cageVertices.size(); ++i) EXPECT_EQ(german.cageVertices[i].x, c.cageVertices[i].x);
  EXPECT_EQ(german.tolerance, c.tolerance);
  EXPECT_EQ(german.layout.voxelSize, c.layout.voxelSize);
  EXPECT_EQ(german.statsJson, c.statsJson);
}

}  // namespace
}  // namespace cagebake
