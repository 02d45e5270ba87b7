// cagebake verify WEIGHTS: numerical checks of a weights file (docs/cli.md).
#include <iostream>
#include <memory>
#include <sstream>

#include "cagebake/grids/error.h"
#include "cagebake/grids/weights_checks.h"
#include "cagebake/grids/weights_file.h"
#include "cli_support.h"

namespace cagebake::cli {
namespace {

struct VerifyOptions {
  CommonOptions common;
  std::string file;
  double maxUnityError = 1e-9;   // closed forms reach ~1e-15; 1e-9 catches any real defect
  double maxLinearError = 1e-8;  // relative to the cage diagonal; closed forms reach ~1e-13
};

std::string scientific(double v) {
  std::ostringstream s;
  s.precision(3);
  s << std::scientific << v;
  return s.str();
}

int runVerify(const VerifyOptions& o) {
  const auto threads = limitThreads(o.common);
  if (hasExtension(o.file, "vdb"))
    throw Error(ExitCode::Usage, o.file, "verifying harmonic bakes is not available in this version");
  const BoundWeights w = readWeightsFile(o.file);
  const WeightChecks c = checkWeights(w);
  std::vector<std::string> failures;
  if (c.nonFinite)
    failures.push_back("finite weights: " + std::to_string(c.nonFinite) + " weights are NaN or infinite");
  if (!(c.maxUnityError <= o.maxUnityError))
    failures.push_back("partition of unity: max |sum w - 1| = " + scientific(c.maxUnityError) + " at point " +
                       std::to_string(c.worstUnityPoint) + " exceeds " + scientific(o.maxUnityError));
  if (!(c.maxLinearError <= o.maxLinearError))
    failures.push_back("linear precision: max |sum w c - x| / diagonal = " + scientific(c.maxLinearError) +
                       " at point " + std::to_string(c.worstLinearPoint) + " exceeds " + scientific(o.maxLinearError));
  for (const std::string& f : failures) std::cerr << "cagebake: check failed: " << o.file << ": " << f << "\n";
  say(o.common, failures.empty() ? "verify: all checks passed for " + o.file
                                 : "verify: " + std::to_string(failures.size()) + " checks failed for " + o.file);
  printJson(o.common, {{"command", "verify"},
                       {"file", o.file},
                       {"method", methodName(w.method)},
                       {"points", w.model.points.size()},
                       {"max_unity_error", c.maxUnityError},
                       {"max_linear_error_relative", c.maxLinearError},
                       {"min_weight", c.minWeight},
                       {"max_weight", c.maxWeight},
                       {"non_finite", c.nonFinite},
                       {"points_extended", c.flaggedOutside},
                       {"passed", failures.empty()},
                       {"failures", failures}});
  return failures.empty() ? 0 : static_cast<int>(ExitCode::CheckFailed);
}

}  // namespace

void registerVerify(CLI::App& app, int& exitCode) {
  auto options = std::make_shared<VerifyOptions>();
  CLI::App* sub = app.add_subcommand("verify", "Check a weights file numerically; exit 1 when a check fails");
  sub->add_option("file", options->file, "Weights file")->required();
  sub->add_option("--max-unity-error", options->maxUnityError, "Threshold for max |sum w - 1|")->capture_default_str();
  sub->add_option("--max-linear-error", options->maxLinearError,
                  "Threshold for max |sum w c - x| relative to the cage diagonal")->capture_default_str();
  addCommonOptions(*sub, options->common);
  sub->callback([options, &exitCode] { exitCode = runVerify(*options); });
}

}  // namespace cagebake::cli
