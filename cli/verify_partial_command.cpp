// cagebake verify PART.vdb: what can be checked of a partial bake alone (docs/farm.md): the
// grids undamaged, the range complete, its vertices' residuals; Σw = 1 and linear precision need
// every vertex, so `merge` checks them.
#include "cagebake/bake/merge_bake.h"
#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/error.h"
#include "verify_bake.h"

namespace cagebake::cli {

int runVerifyPartial(const std::string& file, const CommonOptions& common, const VerifyBakeOptions& o) {
  for (CLI::Option* opt : {o.modelOption, o.againstOption, o.reportOption, o.reportVerticesOption})
    if (opt && opt->count() > 0)
      throw Error(ExitCode::Usage, opt->get_name(), "needs a whole bake; " + file + " is a partial bake: merge the parts first");
  const auto threads = limitThreads(common);
  const PartialBakeCheck r = checkPartialBake(file);
  const BakeMetadata& m = r.metadata;
  const double threshold = o.thresholds.maxResidual >= 0.0 ? o.thresholds.maxResidual : m.residualTarget;
  const bool passed = r.maxResidual <= threshold;
  const std::string range = std::to_string(m.partFirst) + "-" + std::to_string(m.partLast);
  nlohmann::json checks = nlohmann::json::array();
  checks.push_back({{"key", "grids_undamaged"}, {"name", "grids undamaged"}, {"value", r.grids}, {"passed", true}});
  checks.push_back({{"key", "residual"}, {"name", "solver residual"}, {"quantity", "max residual of the range"},
                    {"value", r.maxResidual}, {"threshold", threshold}, {"bound", "max"},
                    {"where", "at cage vertex " + std::to_string(r.worstVertex)}, {"passed", passed}});
  const nlohmann::json document = {
      {"command", "verify"}, {"file", file}, {"kind", "bake"}, {"partial", true}, {"format_version", m.formatVersion},
      {"part_vertices", {m.partFirst, m.partLast}}, {"cage_vertices", m.cageVertices.size()},
      {"part_of", nlohmann::json::parse(m.partBake, nullptr, false)}, {"check_blocks", r.checkBlocks},
      {"not_checked", "partition of unity, weight range and linear precision need every vertex: cagebake merge checks them"},
      {"checks", checks}, {"passed", passed}};
  if (common.json || !o.jsonReport.empty()) emitVerifyJson(common, o, document);
  if (!common.quiet && !common.json)
    std::cout << file << ": partial bake"
              << (m.formatVersion == kBakeFormatVersionAdaptive ? " (version 2, " + std::to_string(m.levels) + " levels)" : "")
              << ", cage vertices " << range << " of 0-" << m.cageVertices.size() - 1 << ": "
              << r.grids << " grids undamaged, max residual " << r.maxResidual << (passed ? " within " : " over ")
              << threshold << "; partition of unity and linear precision are checked by cagebake merge\n";
  if (!passed) {
    std::cerr << "cagebake: error: " << file << ": check failed: solver residual " << r.maxResidual << " at cage vertex "
              << r.worstVertex << " exceeds " << threshold << "\n";
    return int(ExitCode::CheckFailed);
  }
  return 0;
}

}  // namespace cagebake::cli
