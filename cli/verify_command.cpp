// cagebake verify WEIGHTS: numerical checks of a weights file (docs/cli.md).
#include <limits>
#include <iostream>
#include <memory>
#include <sstream>

#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/weights_checks.h"
#include "cagebake/grids/weights_file.h"
#include "cagebake/verify/bake_checks.h"
#include "cli_support.h"
#include "verify_bake.h"

namespace cagebake::cli {
namespace {

struct VerifyOptions {
  CommonOptions common;
  std::string file;
  double maxUnityError = 1e-9;   // closed forms reach ~1e-15; 1e-9 catches any real defect
  double maxLinearError = 1e-8;  // relative to the cage diagonal; closed forms reach ~1e-13
  bool unityGiven = false, linearGiven = false;
  VerifyBakeOptions bake;  // bakes (.vdb), and --json [REPORT] (verify_bake.h)
};

// Harmonic weights sampled from a bake: partition of unity holds to rounding (the binder
// normalises), linear precision to the bake's discretisation (docs/runtime.md).
constexpr double kHarmonicUnityError = 1e-6;
constexpr double kHarmonicLinearError = 1e-4;

int runVerify(const VerifyOptions& o) {
  const auto threads = limitThreads(o.common);
  if (isBakePath(o.file))
    return runVerifyBake(o.file, o.common, o.bake, o.unityGiven ? std::optional<double>(o.maxUnityError) : std::nullopt,
                         o.linearGiven ? std::optional<double>(o.maxLinearError) : std::nullopt);
  rejectBakeOnlyOptions(o.file, o.bake);
  if (!o.bake.jsonReport.empty()) checkOutputWritable(o.bake.jsonReport, {o.file});
  const BoundWeights w = readWeightsFile(o.file);
  const WeightChecks c = checkWeights(w);
  // Harmonic: the bars unless given, and linear precision over the points inside (an
  // outside policy's weights do not reproduce their point).
  const bool harmonic = w.method == WeightMethod::Harmonic;
  const double maxUnityError = harmonic && !o.unityGiven ? kHarmonicUnityError : o.maxUnityError;
  // Positive mean value coordinates give up linear precision where visibility cuts the cage
  // (docs/coordinates.md): checked only when asked, and positivity instead.
  const bool positive = w.method == WeightMethod::PositiveMeanValue;
  const double maxLinearError = harmonic && !o.linearGiven ? kHarmonicLinearError
                                : positive && !o.linearGiven ? std::numeric_limits<double>::infinity()
                                                             : o.maxLinearError;
  const double linearError = harmonic ? c.maxLinearErrorUnextended : c.maxLinearError;
  const std::size_t linearPoint = harmonic ? c.worstLinearUnextendedPoint : c.worstLinearPoint;
  std::vector<std::string> failures;
  if (c.nonFinite)
    failures.push_back("finite weights: " + std::to_string(c.nonFinite) + " weights are NaN or infinite");
  if (!(c.maxUnityError <= maxUnityError))
    failures.push_back("partition of unity: max |sum w - 1| = " + scientific(c.maxUnityError) + " at point " +
                       std::to_string(c.worstUnityPoint) + " exceeds " + scientific(maxUnityError));
  if (!(linearError <= maxLinearError))
    failures.push_back("linear precision: max |sum w c - x| / diagonal = " + scientific(linearError) + " at point " +
                       std::to_string(linearPoint) + (harmonic ? " (points inside the cage)" : "") + " exceeds " +
                       scientific(maxLinearError));
  if (positive && !(c.minWeight >= 0.0))
    failures.push_back("positivity: min w = " + scientific(c.minWeight) + " is negative (positive mean value coordinates)");
  for (const std::string& f : failures) std::cerr << "cagebake: check failed: " << o.file << ": " << f << "\n";
  emitVerifyJson(o.common, o.bake, {{"command", "verify"},
                       {"file", o.file},
                       {"method", methodName(w.method)},
                       {"points", w.model.points.size()},
                       {"max_unity_error", c.maxUnityError},
                       {"max_linear_error_relative", c.maxLinearError},
                       {"max_linear_error_inside_relative", c.maxLinearErrorUnextended},
                       {"max_unity_error_threshold", maxUnityError},
                       {"max_linear_error_threshold", maxLinearError},
                       {"min_weight", c.minWeight},
                       {"max_weight", c.maxWeight},
                       {"non_finite", c.nonFinite},
                       {"points_extended", c.flaggedOutside},
                       {"passed", failures.empty()},
                       {"failures", failures}});
  // After the --json REPORT file: a failed write must not follow a success line.
  say(o.common, failures.empty() ? "verify: all checks passed for " + o.file
                                 : "verify: " + std::to_string(failures.size()) + " checks failed for " + o.file);
  return failures.empty() ? 0 : static_cast<int>(ExitCode::CheckFailed);
}

}  // namespace

void registerVerify(CLI::App& app, int& exitCode) {
  auto options = std::make_shared<VerifyOptions>();
  CLI::App* sub = app.add_subcommand("verify", "Check a weights file or a harmonic bake numerically; exit 1 when a check fails");
  sub->add_option("file", options->file, "Weights file, or a harmonic bake (.vdb)");  // required: see resolveVerifyArguments
  CLI::Option* unity = sub->add_option("--max-unity-error", options->maxUnityError,
                                       "Threshold for max |sum w - 1| (harmonic weights and bakes: 1e-6)")
                            ->check(finiteNumber(0.0))
                            ->capture_default_str();
  CLI::Option* linear = sub->add_option("--max-linear-error", options->maxLinearError,
                                        "Threshold for max |sum w c - x| relative to the cage diagonal (harmonic: 1e-4, "
                                        "over the points inside the cage; bakes: 1e-5)")
                             ->check(finiteNumber(0.0))
                             ->capture_default_str();
  addCommonOptions(*sub, options->common);
  addVerifyBakeOptions(*sub, options->bake);
  sub->callback([options, unity, linear, &exitCode] {
    resolveVerifyArguments(options->file, options->common, options->bake);
    options->unityGiven = unity->count() > 0;
    options->linearGiven = linear->count() > 0;
    exitCode = runVerify(*options);
  });
}

}  // namespace cagebake::cli
