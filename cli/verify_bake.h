// `cagebake verify BAKE.vdb` (docs/verify.md): the bake's options and the command; the
// weights-file part stays in verify_command.cpp, which registers these options too.
#pragma once

#include <optional>
#include <string>

#include "cagebake/verify/bake_checks.h"
#include "cli_support.h"

namespace cagebake::cli {

struct VerifyBakeOptions {
  BakeThresholds thresholds;  // bake defaults; the given ones are copied in by registerBakeOptions
  std::string model, against, reportDir, reportVertices;
  // --json [REPORT]: the summary on stdout (CommonOptions::json) or in this file.
  std::string jsonReport;
  CLI::Option* jsonOption = nullptr;
  CLI::Option *minWeight = nullptr, *maxWeight = nullptr, *maxResidual = nullptr, *maxOutsideFraction = nullptr,
              *maxWeightDifference = nullptr, *maxRmsWeightDifference = nullptr, *maxDeformationDifference = nullptr,
              *maxBandUnityError = nullptr, *maxBandLinearError = nullptr, *maxInterfaceJump = nullptr, *maxBarycentricError = nullptr, *modelOption = nullptr, *againstOption = nullptr, *reportOption = nullptr, *reportVerticesOption = nullptr;
};

// Adds the bake options (--model, --against, --report, --report-vertices, the bake
// thresholds) and replaces the common --json flag by --json [REPORT].
void addVerifyBakeOptions(CLI::App& sub, VerifyBakeOptions& options);

// After parsing: resolves --json [REPORT] into common.json / options.jsonReport, and FILE when
// the positional was taken by --json (`verify --json FILE`). Throws CLI::RequiredError when
// there is no FILE.
void resolveVerifyArguments(std::string& file, CommonOptions& common, VerifyBakeOptions& options);

// Refuses (exit 64) the bake-only options given with a weights file.
void rejectBakeOnlyOptions(const std::string& file, const VerifyBakeOptions& options);

// True when FILE is to be verified as a bake: it ends in .vdb or starts with OpenVDB's magic.
bool isBakePath(const std::string& file);

// The JSON document: on stdout (--json) or written atomically to options.jsonReport.
void emitVerifyJson(const CommonOptions& common, const VerifyBakeOptions& options, const nlohmann::json& document);

// Runs the bake checks; unity/linear are the shared --max-unity-error / --max-linear-error
// when given. Returns 0 or 1 (a check failed); throws cagebake::Error otherwise.
// A partial bake (docs/farm.md): the checks one part allows (verify_partial_command.cpp).
int runVerifyPartial(const std::string& file, const CommonOptions& common, const VerifyBakeOptions& options);
int runVerifyBake(const std::string& file, const CommonOptions& common, const VerifyBakeOptions& options,
                  std::optional<double> maxUnityError, std::optional<double> maxLinearError);

}  // namespace cagebake::cli
