// Exit 64: usage errors. The command line is refused before any file is read or written.
#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

class CliUsage : public CliTest {
 protected:
  void SetUp() override {
    cage_ = cubeCage();
    model_ = insideModel();
    out_ = path("w.cbw");
  }
  std::string cage_, model_, out_;
};

TEST_F(CliUsage, UnknownOption) {
  expectError(run({"bind", cage_, model_, "-o", out_, "--method", "mvc", "--bogus"}), 64, "", {"--bogus"});
}

TEST_F(CliUsage, UnknownTopLevelOption) { expectError(run({"--frobnicate"}), 64, "", {}); }

// Before a subcommand, an unknown option or word is named in the message.
TEST_F(CliUsage, UnknownTopLevelOptionIsNamed) {
  expectError(run({"--frobnicate"}), 64, "", {"--frobnicate"});
}
TEST_F(CliUsage, UnknownSubcommandIsNamed) {
  expectError(run({"frobnicate", cage_}), 64, "", {"frobnicate"});
}

TEST_F(CliUsage, MissingOutputOption) {
  expectError(run({"bind", cage_, model_, "--method", "mvc"}), 64, "", {"--output", "required"});
}

TEST_F(CliUsage, MissingPositionalArgument) {
  expectError(run({"bind", cage_, "-o", out_, "--method", "mvc"}), 64, "", {"model", "required"});
}

TEST_F(CliUsage, MissingOptionValue) {
  expectError(run({"bind", cage_, model_, "-o", out_, "--method"}), 64, "", {"--method"});
}

TEST_F(CliUsage, DeformMissingArguments) {
  expectError(run({"deform", path("w.cbw")}), 64, "", {"required"});
}

TEST_F(CliUsage, InfoMissingFile) { expectError(run({"info"}), 64, "", {"file", "required"}); }

TEST_F(CliUsage, VerifyMissingFile) { expectError(run({"verify"}), 64, "", {"file", "required"}); }

TEST_F(CliUsage, NoSubcommand) { expectError(run({}), 64, "", {"subcommand"}); }

TEST_F(CliUsage, BadMethodValue) {
  expectError(run({"bind", cage_, model_, "-o", out_, "--method", "harmonic"}), 64, "", {"--method", "harmonic"});
}

TEST_F(CliUsage, MethodRequiredForCageMesh) {
  expectError(run({"bind", cage_, model_, "-o", out_}), 64, cage_, {"--method"});
}

TEST_F(CliUsage, OutsidePolicyWithMvc) {
  expectError(run({"bind", cage_, model_, "-o", out_, "--method", "mvc", "--outside", "error"}), 64, "",
              {"--outside", "mean value"});
}

TEST_F(CliUsage, OutsideExtendWithMvc) {
  expectError(run({"bind", cage_, model_, "-o", out_, "--method", "mvc", "--outside", "extend"}), 64, "",
              {"--outside"});
}

TEST_F(CliUsage, BadOutsideValue) {
  expectError(run({"bind", cage_, model_, "-o", out_, "--method", "green", "--outside", "nearest"}), 64, "",
              {"--outside", "nearest"});
}

TEST_F(CliUsage, BadMaxMemoryText) {
  expectError(run({"bind", cage_, model_, "-o", out_, "--method", "mvc", "--max-memory", "lots"}), 64, "",
              {"--max-memory", "lots", "not a size"});
}

TEST_F(CliUsage, BadMaxMemoryUnit) {
  expectError(run({"bind", cage_, model_, "-o", out_, "--method", "mvc", "--max-memory", "12Q"}), 64, "",
              {"--max-memory", "not a size"});
}

TEST_F(CliUsage, ZeroMaxMemory) {
  expectError(run({"bind", cage_, model_, "-o", out_, "--method", "mvc", "--max-memory", "0"}), 64, "",
              {"--max-memory", "not a size"});
}

TEST_F(CliUsage, NegativeMaxMemory) {
  expectError(run({"bind", cage_, model_, "-o", out_, "--method", "mvc", "--max-memory", "-5M"}), 64, "",
              {"--max-memory", "not a size"});
}

// Fixed: parseBytes() used to cast value * scale to uint64 without a range check (undefined
// behaviour above 2^64; on x86-64 "1e30T" became a limit of 0 B and bind failed with exit 69).
// Sizes of 2^63 bytes and more are now a usage error.
TEST_F(CliUsage, HugeMaxMemoryIsNotZero) {
  const RunResult r = run({"bind", cage_, model_, "-o", out_, "--method", "mvc", "--max-memory", "1e30T"});
  EXPECT_TRUE(r.exitCode == 0 || r.exitCode == 64) << r.describe();
}

TEST_F(CliUsage, HugeMaxMemoryIsAUsageError) {
  expectError(run({"bind", cage_, model_, "-o", out_, "--method", "mvc", "--max-memory", "1e30T"}), 64, "",
              {"--max-memory", "1e30T", "too large"});
  expectError(run({"bind", cage_, model_, "-o", out_, "--method", "mvc", "--max-memory", "8388608T"}), 64, "",
              {"--max-memory", "too large"});  // exactly 2^63 bytes
}

TEST_F(CliUsage, LargestMaxMemoryIsAccepted) {
  const RunResult r = run({"bind", cage_, model_, "-o", out_, "--method", "mvc", "--max-memory", "8388607T"});
  EXPECT_EQ(r.exitCode, 0) << r.describe();
}

TEST_F(CliUsage, ThreadsZeroOnBind) {
  expectError(run({"bind", cage_, model_, "-o", out_, "--method", "mvc", "--threads", "0"}), 64, "", {"--threads"});
}

TEST_F(CliUsage, ThreadsZeroOnDeform) {
  expectError(run({"deform", path("w.cbw"), cage_, "-o", path("out.xyz"), "--threads", "0"}), 64, "", {"--threads"});
}

TEST_F(CliUsage, ThreadsZeroOnInfo) { expectError(run({"info", cage_, "--threads", "0"}), 64, "", {"--threads"}); }

TEST_F(CliUsage, ThreadsZeroOnVerify) {
  expectError(run({"verify", path("w.cbw"), "--threads", "0"}), 64, "", {"--threads"});
}

TEST_F(CliUsage, ThreadsNotANumber) {
  expectError(run({"bind", cage_, model_, "-o", out_, "--method", "mvc", "--threads", "many"}), 64, "",
              {"--threads"});
}

TEST_F(CliUsage, VerifyBadThreshold) {
  expectError(run({"verify", path("w.cbw"), "--max-unity-error", "abc"}), 64, "", {"--max-unity-error"});
}

TEST_F(CliUsage, BindFromSomethingThatIsNotABake) {
  // Binding from a .vdb works since the runtime (cli_runtime_test.cpp); a text file named
  // .vdb is bad input data.
  const std::string bake = input("bake.vdb", "not really a bake\n");
  expectError(run({"bind", bake, model_, "-o", out_}), 65, bake, {"not an OpenVDB file"});
}

}  // namespace
}  // namespace cagebake_cli_test
