// `cagebake bake` as one library call, shared by the CLI and the Python module so that both
// write the same bytes (docs/bake.md): option checks, the memory plan (the widest block of cage
// vertices that fits the limit, the re-entrant-edge patch given up first, refusal with exit 69
// when one vertex at a time does not fit), the bake, its accuracy checks and the atomic write
// (writeHarmonicBake, bake_writer.h).
//
//   const Cage cage = loadCage("cage.obj");               // grids/mesh_io.h: read + validate
//   HarmonicFileOptions options;                          // the CLI's defaults
//   options.resolution = 64;
//   const HarmonicFileResult r = bakeHarmonicFile(cage, "cage.obj", "cage.vdb", options);
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "cagebake/bake/bake_domain.h"
#include "cagebake/bake/bake_writer.h"
#include "cagebake/bake/interrupter.h"
#include "cagebake/bake/reentrant_patch.h"
#include "cagebake/grids/cage.h"

namespace cagebake {

// What `cagebake bake` takes (docs/cli.md "bake"); the defaults are its defaults.
struct HarmonicFileOptions {
  int resolution = kDefaultResolution;  // [kMinResolution, kMaxResolution] (bake_domain.h)
  double tolerance = 1e-6;     // (0, 1)
  int maxIterations = 200;     // >= 1
  double prune = 1e-9;         // [0, 1e-3)
  bool allowInexact = false;   // write even when a check of the weights fails
  bool edgeRefinement = true;  // the 2x patch around re-entrant edges (dropped first for memory)
  ReentrantPatchOptions reentrant;  // that patch's edges, radius and budget (reentrant_patch.h)
  std::uint64_t maxMemoryBytes = 0;  // 0: defaultMemoryLimit() (75% of RAM)
  std::string toolVersion;           // the file's cagebake.tool_version
  // progress(vertices solved, total, iterations of the last block), after every block.
  std::function<void(int, int, int)> progress;
  // Asked between phases and blocks (interrupter.h); not owned, may be null.
  Interrupter* interrupter = nullptr;
  // One line per decision of the memory plan ("memory: solving 8 cage vertices at a time ...").
  std::function<void(const std::string&)> note;
  // Non-empty: a partial bake of these cage vertices, "A-B" or "i/n" (partial_bake.h, docs/farm.md).
  std::string vertices;
  // Non-empty: interior control handles read from this file (control_handles.h, docs/handles.md).
  // The bake is then of the control cage (V + H weight grids), without the re-entrant patch;
  // `vertices` then ranges over the V + H control vertices (uniform and adaptive bakes alike).
  // planHarmonicFile plans the same.
  std::string controls;
};

// The memory plan bakeHarmonicFile makes, without baking (cagebake plan): the block width, the
// edge refinement, the estimated peak and the part of it that is output grids (one per vertex
// plus cage.sdf). Throws the Usage and Resources errors of bakeHarmonicFile, and with
// options.controls the handle file's (control_handles.h).
struct HarmonicFilePlan {
  int blockLanes = 0;
  std::string edgeRefinement;
  double estimatedBytes = 0.0;
  double gridBytes = 0.0;
  int controlVertices = 0;  // the weight grids: V, or V + H with options.controls (docs/handles.md)
};
HarmonicFilePlan planHarmonicFile(const Cage& cage, const std::string& cageName, const HarmonicFileOptions& options);

struct HarmonicFileResult {
  BakeWriteResult write;        // the bake's statistics, metadata and timings
  int blockLanes = 0;           // cage vertices solved together
  std::string edgeRefinement;   // "on", "off" or "dropped for memory"
  double estimatedBytes = 0.0;  // the plan's estimate of the process's peak
  std::vector<std::string> warnings;  // for the cage: refined patch failed, written though inexact
  // Phases the uniform bake's statistics do not name (the adaptive bake's layout, composite
  // system, hierarchy, solver setup), seconds; empty for the uniform bake. Not in the file.
  std::vector<std::pair<std::string, double>> phaseSeconds;
};

// Checks the options as the CLI does: Error(Usage, "--resolution" | "--tolerance" |
// "--max-iterations" | "--prune" | output, ...) naming the first bad one (the output must end
// in .vdb).
void checkHarmonicFileOptions(const std::string& output, const HarmonicFileOptions& options);

// The solver's options (harmonic_bake.h) for these: resolution, tolerance, maxIterations, the
// patch (refineReentrant = edgeRefinement, reentrant), progress and interrupter; the rest keep
// HarmonicBakeOptions' defaults (margin, residual factor, tinyTheta, 16 lanes, the whole cage,
// no handles). Throws nothing.
HarmonicBakeOptions harmonicBakeOptionsOf(const HarmonicFileOptions& options);

// Bakes `cage` and writes `output` atomically (nothing is left there on any failure).
// cageName names the cage in messages. Throws the Usage errors above; Error(Resources) when
// even one cage vertex at a time is over the memory limit (with the resolution that fits as
// the hint); Error(CannotCreate) when the output cannot be written; Error(CheckFailed) when the
// solve or the accuracy check fails (unless allowInexact); Error(DataError) for a cage too
// small or thin for the resolution, or (naming options.controls) for a handle outside the cage,
// crossing it or within 2 voxels of it; Error(NoInput) for an unreadable handle file; Cancelled when the interrupter says so; std::bad_alloc.
// The file is bitwise the same for any thread count.
HarmonicFileResult bakeHarmonicFile(const Cage& cage, const std::string& cageName, const std::string& output,
                                    const HarmonicFileOptions& options);

}  // namespace cagebake
