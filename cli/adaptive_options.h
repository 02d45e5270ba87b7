// The adaptive bake's options, as `cagebake bake` takes them and `cagebake plan` forwards them to
// every part (docs/cli.md "bake"): one registration and one mapping for both commands, so that a
// plan's parts are baked with exactly the options the plan was made with.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

#include "cagebake/bake/adaptive_bake.h"

namespace cagebake::cli {

struct AdaptiveCliOptions {
  // --levels (1: the uniform bake, version 1; >= 2: adaptive, version 2) and the layout options;
  // their defaults are AdaptiveBakeOptions' (adaptive_bake.h), the one place they are set.
  AdaptiveBakeOptions adaptive;
  bool noGrading = false;
  bool noReentrantPatch = false;
};

// Called with the words of each adaptive option given ({"--levels", "4"}, {"--no-grading"}), after
// the parse, in the order addAdaptiveOptions adds them: `cagebake plan` appends them to every
// part's line.
using ForwardOption = std::function<void(const std::vector<std::string>&)>;

// Adds --levels, --band, --level-width, --band-diagonal, --edge-grade, --level-growth,
// --thin-cells, --align-edges, --grade, --uniform-coverage, --no-grading and --no-reentrant-patch to `sub`,
// bound to `o` (which must outlive the parse); `forward`, when set, is told each one given.
void addAdaptiveOptions(CLI::App& sub, AdaptiveCliOptions& o, const ForwardOption& forward = {});

// The bake's AdaptiveBakeOptions: o's, with --no-grading / --no-reentrant-patch and the solver's
// --no-edge-refinement (which turns both off). Throws Error(Usage, "--levels") for levels < 1 and,
// for levels >= 2, what checkAdaptiveBakeOptions throws.
AdaptiveBakeOptions adaptiveBakeOptionsOf(const AdaptiveCliOptions& o, bool noEdgeRefinement);

}  // namespace cagebake::cli
