// Real cages and models from ../shared/data/qmvc (skipped when absent): bind the Ogre with
// mean value and Green coordinates, deform it by the posed cage, and check that the rest
// cage reproduces the model.
#include <algorithm>
#include <cmath>

#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

class CliRealData : public CliTest {
 protected:
  void SetUp() override {
    qmvc_ = std::string(sharedDataDir()) + "/qmvc";
    for (const char* name : {"Ogre.obj", "Ogre_Cage.obj", "Ogre_Cage_Deformed.obj"})
      if (!fileExists(qmvc_ + "/" + name))
        GTEST_SKIP() << "shared test data not found: " << qmvc_ << "/" << name
                     << " (expected from CAGEBAKE_SHARED_DATA; see ../shared/data/README.md)";
    modelPath_ = qmvc_ + "/Ogre.obj";
    cage_ = qmvc_ + "/Ogre_Cage.obj";
    posed_ = qmvc_ + "/Ogre_Cage_Deformed.obj";
    model_ = parseObjVertices(readFile(modelPath_));
    ASSERT_EQ(model_.size(), 26155u);
    Point lo = model_.front(), hi = lo;
    for (const Point& p : model_)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], p[k]);
        hi[k] = std::max(hi[k], p[k]);
      }
    diagonal_ = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                          (hi[2] - lo[2]) * (hi[2] - lo[2]));
  }

  void bindAndDeform(const std::string& method) {
    const std::string w = path(method + ".cbw");
    const RunResult bind = run({"bind", cage_, modelPath_, "-o", w, "--method", method, "--quiet"});
    ASSERT_EQ(bind.exitCode, 0) << bind.describe();
    ASSERT_TRUE(fileExists(w));

    const RunResult verify = run({"verify", w});
    EXPECT_EQ(verify.exitCode, 0) << verify.describe();

    // Posed cage: the deformed model is written, with the model's faces.
    const std::string posedOut = path(method + "_posed.obj");
    const RunResult posed = run({"deform", w, posed_, "-o", posedOut});
    ASSERT_EQ(posed.exitCode, 0) << posed.describe();
    ASSERT_TRUE(fileExists(posedOut));
    const std::vector<Point> moved = parseObjVertices(readFile(posedOut));
    ASSERT_EQ(moved.size(), model_.size());
    for (const Point& p : moved)
      ASSERT_TRUE(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]));
    EXPECT_GT(maxDifference(moved, model_), 1e-3 * diagonal_) << "the posed cage did not move the model";

    // Rest cage: the model comes back (exactly for MVC, displacement form; to linear
    // precision for Green).
    const std::string restOut = path(method + "_rest.xyz");
    const RunResult rest = run({"deform", w, cage_, "-o", restOut});
    ASSERT_EQ(rest.exitCode, 0) << rest.describe();
    EXPECT_LE(maxDifference(parseXyz(readFile(restOut)), model_), (method == "mvc" ? 0.0 : 1e-10) * diagonal_);
  }

  std::string qmvc_, modelPath_, cage_, posed_;
  std::vector<Point> model_;
  double diagonal_ = 0.0;
};

TEST_F(CliRealData, OgreMeanValue) { bindAndDeform("mvc"); }
TEST_F(CliRealData, OgreGreen) { bindAndDeform("green"); }

}  // namespace
}  // namespace cagebake_cli_test
