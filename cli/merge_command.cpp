// cagebake merge PART... -o BAKE.vdb: partial bakes into the whole bake (docs/farm.md).
#include <memory>

#include "cagebake/bake/merge_bake.h"
#include "cagebake/grids/error.h"
#include "cli_support.h"

namespace cagebake::cli {
namespace {

struct MergeOptions {
  CommonOptions common;
  std::vector<std::string> parts;
  std::string output;
};

int runMerge(const MergeOptions& o) {
  const auto threads = limitThreads(o.common);
  Stopwatch clock;
  const MergeResult r = mergePartialBakes(o.parts, o.output);
  for (const std::string& w : r.warnings) warn(o.common, o.parts.front(), w);
  say(o.common, "merged " + std::to_string(o.parts.size()) + " parts (" + std::to_string(r.cageVertices) +
                    " cage vertices) in " + std::to_string(clock.seconds()) + " s -> " + o.output);
  nlohmann::json phases = nlohmann::json::object();
  for (const auto& ph : r.phases) phases[ph.name] = {{"wall", ph.wall}, {"cpu", ph.cpu}};
  printJson(o.common, {{"command", "merge"},
                       {"phases", phases},
                       {"parts", o.parts},
                       {"output", o.output},
                       {"cage_vertices", r.cageVertices},
                       {"cage_fingerprint", r.metadata.cageFingerprint},
                       {"max_unity_error", r.metadata.maxUnityError},
                       {"max_linear_error", r.metadata.maxLinearError},
                       {"max_iterations", r.metadata.maxIterations},
                       {"seconds_read", r.secondsRead},
                       {"seconds_write", r.secondsWrite},
                       {"seconds_total", clock.seconds()}});
  return 0;
}

}  // namespace

void registerMerge(CLI::App& app, int& exitCode) {
  auto options = std::make_shared<MergeOptions>();
  CLI::App* sub = app.add_subcommand("merge", "Merge partial bakes (bake --vertices) into the whole bake, bit for bit");
  sub->add_option("parts", options->parts, "Partial bakes, in any order, covering every cage vertex once")->required();
  sub->add_option("-o,--output", options->output, "Bake file (.vdb)")->required();
  addCommonOptions(*sub, options->common);
  sub->callback([options, &exitCode] { exitCode = runMerge(*options); });
}

}  // namespace cagebake::cli
