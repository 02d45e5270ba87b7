// cagebake.bake(): the CLI's bake pipeline (bake_pipeline.h) run on a worker thread while the
// calling thread, holding the GIL only to call back, reports progress and cancels.
#pragma once

#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "cagebake/bake/adaptive_bake.h"
#include "cagebake/bake/bake_pipeline.h"
#include "cagebake/grids/cage.h"

namespace cagebake::python {

// d["max_iterations"], d["max_residual"], d["max_unity_error"], d["max_linear_error"] from a
// bake's figures (HarmonicBakeStats after a bake, BakeMetadata of an opened one: same names).
template <class Figures>
void putSolveFigures(pybind11::dict& d, const Figures& f) {
  d["max_iterations"] = f.maxIterations;
  d["max_residual"] = f.maxResidual;
  d["max_unity_error"] = f.maxUnityError;
  d["max_linear_error"] = f.maxLinearError;
}

// Runs bakeHarmonicFile(cage, cageName, path, options) with the GIL released. progress (None
// or a callable) is called as progress(vertices_solved, total) from the calling thread, with
// the GIL held, at each of the bake's safe points (interrupter.h); returning False cancels,
// and so does an exception it raises (re-raised here) or Ctrl-C (KeyboardInterrupt).
// A cancelled bake raises cagebake.Cancelled (or the callback's exception) and writes nothing.
// adaptive.levels >= 2 bakes adaptively (bakeAdaptiveFile, a version-2 file), as `cagebake bake
// --levels`; 1 is the uniform bake. Returns the summary dict documented in docs/python.md.
pybind11::dict bakeToFile(const Cage& cage, const std::string& cageName, std::vector<std::string> warnings,
                          const std::string& path, HarmonicFileOptions options, const pybind11::object& progress,
                          int threads, const AdaptiveBakeOptions& adaptive);

// The adaptive options of cagebake.bake(levels=, band=, grading=, edge_grade=, level_growth=) as
// `cagebake bake --levels --band [--no-grading] --edge-grade --level-growth` makes them (grading
// is off without edge refinement too; the rest are AdaptiveBakeOptions' defaults, the CLI's).
// Throws Error(Usage) as the CLI does (ValueError in Python).
AdaptiveBakeOptions adaptiveOptions(int levels, int band, bool grading, bool edgeRefinement, double edgeGrade,
                                    double levelGrowth);

}  // namespace cagebake::python
