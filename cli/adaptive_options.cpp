#include "adaptive_options.h"

#include <cstdio>

#include "cagebake/grids/error.h"

namespace cagebake::cli {
namespace {

// A default for a help line: 0.03, 4 (not std::to_string's 0.030000).
std::string shortNumber(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

}  // namespace

void addAdaptiveOptions(CLI::App& sub, AdaptiveCliOptions& o, const ForwardOption& forward) {
  const AdaptiveBakeOptions d;  // the defaults the help lines print
  const auto option = [&](const std::string& name, auto& value, const std::string& help) {
    CLI::Option* added = sub.add_option(name, value, help);
    if (forward) added->each([forward, name](const std::string& v) { forward({name, v}); });
  };
  const auto flag = [&](const std::string& name, bool& value, const std::string& help) {
    CLI::Option* added = sub.add_flag(name, value, help);
    if (forward) added->each([forward, name](const std::string&) { forward({name}); });
  };
  option("--levels", o.adaptive.levels,
         "Grid levels: 1 the uniform bake (version-1 file); >= 2 an adaptive bake (version-2 file; default " +
             std::to_string(d.levels) + "; a cage that the finest level nearly covers is baked uniformly, see "
             "--uniform-coverage)");
  option("--band", o.adaptive.bandWidth,
         "Adaptive: fine voxels of the finest level around the cage (default " + std::to_string(d.bandWidth) + ")");
  option("--level-width", o.adaptive.levelWidth,
         "Adaptive: cells of each coarser level before the next one starts (default " + std::to_string(d.levelWidth) + ")");
  option("--band-diagonal", o.adaptive.bandDiagonal,
         "Adaptive: the finest level reaches at least this fraction of the bounding-box diagonal from the cage "
         "(a band of fixed world width; default " + shortNumber(d.bandDiagonal) + ")");
  option("--edge-grade", o.adaptive.edgeGradeVoxels,
         "Adaptive: graded refinement toward every cage edge, level l only at >= C 4^l fine voxels from one "
         "(default C = " + shortNumber(d.edgeGradeVoxels) + ", 0 off)");
  option("--level-growth", o.adaptive.levelGrowth,
         "Adaptive: each coarser level starts at least this many times as far from the cage as the last "
         "(4: cells ~ sqrt(distance); default " + shortNumber(d.levelGrowth) + ", 0 off)");
  option("--thin-cells", o.adaptive.thinCells,
         "Adaptive: a coarser level only where the cage is at least this many of its cells thick along each axis "
         "(default " + std::to_string(d.thinCells) + ", 0 off)");
  option("--align-edges", o.adaptive.alignEdges,
         "Adaptive: shift the grid by up to half a voxel so that axis-aligned re-entrant edges fall this fraction "
         "of a voxel above a sample row, in [0, 1) (default: no shift)");
  option("--grade", o.adaptive.gradeVoxels,
         "Adaptive: graded refinement toward re-entrant edges, level l only at >= C 4^l fine voxels from them "
         "(default C = " + shortNumber(d.gradeVoxels) + ")");
  option("--uniform-coverage", o.adaptive.uniformCoverage,
         "Adaptive: bake uniformly (version 1) when the finest level would cover at least this share of the cage's "
         "cells (thin or small cages; default " + shortNumber(d.uniformCoverage) + ", above 1 never)");
  flag("--no-grading", o.noGrading,
       "Adaptive: no graded refinement toward re-entrant edges (--no-edge-refinement also turns it off)");
  flag("--no-reentrant-patch", o.noReentrantPatch,
       "Adaptive: no 2x patch around re-entrant edges in the finest level (--no-edge-refinement also turns it off)");
}

AdaptiveBakeOptions adaptiveBakeOptionsOf(const AdaptiveCliOptions& o, bool noEdgeRefinement) {
  AdaptiveBakeOptions a = o.adaptive;
  a.grading = !o.noGrading && !noEdgeRefinement;
  a.patch = !o.noReentrantPatch && !noEdgeRefinement;
  if (a.levels < 1) throw Error(ExitCode::Usage, "--levels", "must be in [1, 16], got " + std::to_string(a.levels));
  if (a.levels > 1) checkAdaptiveBakeOptions(a);
  return a;
}

}  // namespace cagebake::cli
