// cagebake plan CAGE --parts N -o BAKE.vdb: the command lines of a farm bake (docs/farm.md): one
// `cagebake bake --vertices A-B` per part and the `cagebake merge`, for any farm manager.
#include <memory>

#include "cagebake/bake/adaptive_bake.h"
#include "cagebake/bake/bake_pipeline.h"
#include "cagebake/bake/partial_bake.h"
#include "cagebake/grids/error.h"
#include "adaptive_options.h"
#include "cli_support.h"

namespace cagebake::cli {
namespace {

struct PlanOptions : SolveOptions {
  CommonOptions common;
  std::string cage, output, work = "parts", cagebake = "cagebake", maxMemory;
  int parts = 2;
  // The adaptive bake's options, as cagebake bake's (adaptive_options.h): --levels >= 2 (the
  // default) plans the version-2 bake's blocks (its plan is built: the bake's setup time).
  AdaptiveCliOptions adaptive;
  std::vector<std::string> given;  // the bake options given, forwarded to every part
  std::string controls;            // interior control handles (docs/handles.md), forwarded
};

// A word for a POSIX shell: unchanged when it is plain, else in single quotes.
std::string shellWord(const std::string& w) {
  if (!w.empty() && w.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=./:,@%") == std::string::npos)
    return w;
  std::string q = "'";
  for (char c : w) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string shellLine(const std::vector<std::string>& argv) {
  std::string line;
  for (const auto& w : argv) line += (line.empty() ? "" : " ") + shellWord(w);
  return line;
}

int runPlan(const PlanOptions& o) {
  HarmonicFileOptions options = harmonicFileOptionsOf(o);
  options.maxMemoryBytes = o.maxMemory.empty() ? defaultMemoryLimit() : parseBytes(o.maxMemory, "--max-memory");
  checkHarmonicFileOptions(o.output, options);
  if (o.parts < 1) throw Error(ExitCode::Usage, "--parts", "must be >= 1");
  const Cage cage = loadCageAndWarn(o.common, o.cage);
  options.controls = o.controls;
  const AdaptiveBakeOptions adaptive = adaptiveBakeOptionsOf(o.adaptive, o.noEdgeRefinement);
  const HarmonicFilePlan plan =
      adaptive.levels > 1 ? planAdaptiveFile(cage, o.cage, options, adaptive) : planHarmonicFile(cage, o.cage, options);
  const int V = plan.controlVertices, W = plan.blockLanes, blocks = (V + W - 1) / W;
  nlohmann::json parts = nlohmann::json::array();
  std::vector<std::string> merge = {o.cagebake, "merge"};
  std::string text;
  const double perGrid = plan.gridBytes / double(V + 1);
  for (int i = 0; i < o.parts; ++i) {
    const VertexRange r = balancedPart(i, o.parts, V, W, "--parts");
    const std::string out = o.work + "/part-" + std::to_string(i) + ".vdb";
    std::vector<std::string> argv = {o.cagebake, "bake", o.cage, "--vertices",
                                     std::to_string(r.first) + "-" + std::to_string(r.last), "-o", out};
    argv.insert(argv.end(), o.given.begin(), o.given.end());
    // The solve's memory is the whole bake's; the output grids only the range's (and cage.sdf).
    const double memory = plan.estimatedBytes - perGrid * double(V - r.count() - (r.first == 0 ? 0 : 1));
    parts.push_back({{"index", i}, {"vertices", {r.first, r.last}}, {"output", out}, {"argv", argv},
                     {"command", shellLine(argv)}, {"memory_bytes", memory}});
    text += shellLine(argv) + "\n";
    merge.push_back(out);
  }
  merge.insert(merge.end(), {"-o", o.output});
  const std::string header = "# " + std::to_string(o.parts) + " parts of " + o.cage + ": " + std::to_string(V) +
                             " cage vertices in " + std::to_string(blocks) + " blocks of " + std::to_string(W) +
                             "; each part needs about " + formatBytes(parts[0]["memory_bytes"].get<double>()) +
                             " (the whole bake " + formatBytes(plan.estimatedBytes) + ")\n";
  if (o.common.json) {
    printJson(o.common, {{"command", "plan"}, {"cage", o.cage}, {"cage_vertices", V}, {"block_lanes", W},
                         {"blocks", blocks}, {"edge_refinement", plan.edgeRefinement},
                         {"estimated_bytes", plan.estimatedBytes}, {"work", o.work}, {"output", o.output},
                         {"parts", parts},
                         {"merge", {{"argv", merge}, {"command", shellLine(merge)}}},
                         {"setup", {{"argv", {"mkdir", "-p", o.work}}, {"command", shellLine({"mkdir", "-p", o.work})}}}});
  } else if (!o.common.quiet) {
    std::cout << header << shellLine({"mkdir", "-p", o.work}) << "\n" << text << shellLine(merge) << "\n";
  }
  return 0;
}

}  // namespace

void registerPlan(CLI::App& app, int& exitCode) {
  auto o = std::make_shared<PlanOptions>();
  CLI::App* sub = app.add_subcommand("plan", "Print the command lines of a farm bake: one partial bake per part, then the merge");
  sub->add_option("cage", o->cage, "Closed, outward-oriented cage mesh")->required();
  sub->add_option("--parts", o->parts, "Number of parts (at most the bake's blocks of cage vertices)")->required();
  sub->add_option("-o,--output", o->output, "The merged bake file (.vdb)")->required();
  sub->add_option("--work", o->work, "Directory the parts are written to, shared by the farm's machines (default parts)");
  sub->add_option("--cagebake", o->cagebake, "The cagebake executable the lines name (default cagebake)");
  // Bake options: planned with, and forwarded to every part as given.
  const auto forward = [o](const std::string& name) { return [o, name](const std::string& v) { o->given.insert(o->given.end(), {name, v}); }; };
  sub->add_option("--resolution", o->resolution, "As cagebake bake")->each(forward("--resolution"));
  sub->add_option("--tolerance", o->tolerance, "As cagebake bake")->each(forward("--tolerance"));
  sub->add_option("--max-iterations", o->maxIterations, "As cagebake bake")->each(forward("--max-iterations"));
  sub->add_option("--prune", o->prune, "As cagebake bake")->each(forward("--prune"));
  sub->add_option("--max-memory", o->maxMemory, "As cagebake bake (give it so every machine plans the same blocks)")
      ->each(forward("--max-memory"));
  sub->add_flag("--no-edge-refinement", o->noEdgeRefinement, "As cagebake bake")->each([o](const std::string&) {
    o->given.push_back("--no-edge-refinement");
  });
  sub->add_option("--edge-dihedral", o->reentrant.minDihedralDegrees, "As cagebake bake")->each(forward("--edge-dihedral"));
  sub->add_option("--edge-radius", o->reentrant.radius, "As cagebake bake")->each(forward("--edge-radius"));
  sub->add_option("--edge-budget", o->reentrant.maxFineUnknownsRatio, "As cagebake bake")->each(forward("--edge-budget"));
  // Every adaptive option given (the layout's included: the adaptive part identity records them,
  // so merge refuses parts baked without them).
  addAdaptiveOptions(*sub, o->adaptive, [o](const std::vector<std::string>& words) {
    o->given.insert(o->given.end(), words.begin(), words.end());
  });
  sub->add_option("--controls", o->controls, "As cagebake bake (the parts range over the V + H control vertices)")
      ->each(forward("--controls"));
  sub->add_flag("--allow-inexact", o->allowInexact, "As cagebake bake")->each([o](const std::string&) {
    o->given.push_back("--allow-inexact");
  });
  addCommonOptions(*sub, o->common);
  sub->callback([o, &exitCode] { exitCode = runPlan(*o); });
}

}  // namespace cagebake::cli
