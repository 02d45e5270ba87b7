// Exit 1: `verify` on well-formed weights files whose numbers are wrong. The files are made
// through the library (readWeightsFile / writeWeightsFile), so they carry a valid checksum.
#include <nlohmann/json.hpp>

#include "cagebake/grids/weights_file.h"
#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

class CliVerify : public CliTest {
 protected:
  // Loads good weights, lets `edit` perturb them, writes them as <name>.
  template <class Edit>
  std::string perturbed(const std::string& method, const std::string& name, Edit edit) {
    cagebake::BoundWeights w = cagebake::readWeightsFile(boundWeights(method));
    edit(w);
    const std::string out = path(name);
    cagebake::writeWeightsFile(out, w);
    return out;
  }

  std::vector<std::string> checkFailures(const RunResult& r) {
    std::vector<std::string> failures;
    for (const std::string& line : splitLines(r.err))
      if (startsWith(line, "cagebake: check failed: ")) failures.push_back(line);
    return failures;
  }
};

TEST_F(CliVerify, BrokenPartitionOfUnityAndLinearPrecision) {
  const std::string bad = perturbed("mvc", "bad.cbw", [](cagebake::BoundWeights& w) {
    ASSERT_GE(w.vertexWeights.values.size(), 8u);
    w.vertexWeights.values[0] += 0.05;  // point 0: the weights no longer sum to one
    w.vertexWeights.values[w.vertexWeights.values.size() - 1] *= 1.5;  // last point too
  });
  const RunResult r = run({"verify", bad});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  const std::vector<std::string> failures = checkFailures(r);
  ASSERT_EQ(failures.size(), 2u) << r.describe();
  EXPECT_EQ(splitLines(r.err).size(), failures.size()) << "only check lines expected on stderr\n" << r.describe();
  EXPECT_NE(failures[0].find(bad), std::string::npos) << r.describe();
  EXPECT_NE(failures[0].find("partition of unity"), std::string::npos) << r.describe();
  EXPECT_NE(failures[0].find("at point 0"), std::string::npos) << r.describe();
  EXPECT_NE(failures[1].find("linear precision"), std::string::npos) << r.describe();
  EXPECT_NE(r.out.find("2 checks failed"), std::string::npos) << r.describe();
  expectNoNewFiles();
}

// Moving weight between two vertices keeps the sum at one but breaks linear precision.
TEST_F(CliVerify, BrokenLinearPrecisionOnly) {
  const std::string bad = perturbed("mvc", "bad.cbw", [](cagebake::BoundWeights& w) {
    const auto begin = w.vertexWeights.offsets[2];  // point 2's row
    ASSERT_GE(w.vertexWeights.offsets[3] - begin, 2u);
    w.vertexWeights.values[begin] += 0.01;
    w.vertexWeights.values[begin + 1] -= 0.01;
  });
  const RunResult r = run({"verify", bad, "--json"});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  const std::vector<std::string> failures = checkFailures(r);
  ASSERT_EQ(failures.size(), 1u) << r.describe();
  EXPECT_NE(failures[0].find("linear precision"), std::string::npos) << r.describe();
  EXPECT_NE(failures[0].find("at point 2"), std::string::npos) << r.describe();
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.describe();
  EXPECT_EQ(j.at("passed"), false);
  EXPECT_EQ(j.at("failures").size(), 1u);
}

// Green coordinates: a face weight (psi) that is off breaks linear precision.
TEST_F(CliVerify, BrokenGreenFaceWeight) {
  const std::string bad = perturbed("green", "bad.cbw", [](cagebake::BoundWeights& w) {
    ASSERT_FALSE(w.faceWeights.values.empty());
    w.faceWeights.values[0] += 0.1;
  });
  const RunResult r = run({"verify", bad});
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  const std::vector<std::string> failures = checkFailures(r);
  ASSERT_EQ(failures.size(), 1u) << r.describe();
  EXPECT_NE(failures[0].find("linear precision"), std::string::npos) << r.describe();
}

// The thresholds are options: a loose threshold accepts the same file.
TEST_F(CliVerify, LooseThresholdsPass) {
  const std::string bad = perturbed("mvc", "bad.cbw", [](cagebake::BoundWeights& w) {
    w.vertexWeights.values[0] += 1e-6;
  });
  EXPECT_EQ(run({"verify", bad}).exitCode, 1);
  const RunResult r = run({"verify", bad, "--max-unity-error", "1e-3", "--max-linear-error", "1e-3"});
  EXPECT_EQ(r.exitCode, 0) << r.describe();
}

// A perturbed file still deforms: the check is verify's job, deform trusts the file.
TEST_F(CliVerify, PerturbedFileStillReadsAsWellFormed) {
  const std::string bad = perturbed("mvc", "bad.cbw", [](cagebake::BoundWeights& w) {
    w.vertexWeights.values[0] += 0.05;
  });
  const RunResult r = run({"info", bad});
  EXPECT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_NE(r.out.find("kind: weights"), std::string::npos) << r.describe();
}

}  // namespace
}  // namespace cagebake_cli_test
