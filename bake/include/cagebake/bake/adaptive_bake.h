// `cagebake bake --levels L` (L >= 2): an adaptive bake written as a version-2 file
// (docs/harmonic.md "Adaptive bake (opt-in, in progress)", docs/formats.md "Bake, version 2").
//
// Pipeline: the uniform bake's dense voxelisation at the finest level -> adaptive layout
// (bandWidth fine voxels of level 0 around the cage, graded toward re-entrant edges, 2:1
// balanced) -> composite Q1 system with hanging nodes and the uniform bake's cut cells at level 0
// -> Galerkin MGPCG over blocks of cage vertices (the uniform bake's tolerance and stopping rule)
// -> every level's stored nodes (hanging ones with their constrained values); level 0 also stores
// the uniform bake's exterior band, planned and extrapolated exactly as version 1 does it (the
// level-0 rows near the cage are LaplaceSystem's, so the band planner runs on the uniform
// LaplaceSystem and reads only level-0 nodes) -> writeAdaptiveBakeFile, cage.sdf as version 1.
// The uniform path (bakeHarmonicFile with no levels) is not touched.
//
// Guarantees: bitwise-identical files for any thread count; |sum w - 1| and linear precision
// checked at every stored interior node of every level as version 1 checks its samples.
// Near re-entrant edges, the uniform bake's 2x patch runs in level 0 (adaptive_patch.h).
#pragma once

#include <string>

#include "cagebake/bake/bake_pipeline.h"

namespace cagebake {

// The defaults are `cagebake bake`'s and cagebake.bake's (the one place they are set; docs/cli.md
// "bake"), measured by accuracy per unknown on the L and U prisms against an independent FEM and
// by unknowns on the qmvc cages (docs/harmonic.md "Adaptive bake: accuracy near the cage" and
// "Adaptive bake: the default"): edgeGradeVoxels 2.5 with levelGrowth 4 meets the L prism's
// convergence bars; wider bands or level widths buy the median, not the max.
struct AdaptiveBakeOptions {
  // >= 2 (1 is the uniform bake: call bakeHarmonicFile). The CLI's --levels default.
  int levels = 4;
  int bandWidth = 4;          // fine voxels of level 0 around every boundary cell, >= 2
  int levelWidth = 0;         // cells of each level >= 1 before the next coarser (adaptive_layout.h (b)), >= 0
  // Level 0 reaches at least this fraction of the cage's bounding-box diagonal from the surface (a
  // band of fixed world width: max(bandWidth, ceil(bandDiagonal diagonal / voxel)) fine voxels),
  // in [0, 0.5]; 0: bandWidth alone. Measured, not the default: its unknowns grow like the volume.
  double bandDiagonal = 0.0;
  // Level l >= 1 starts at least levelGrowth times as far from the surface as level l - 1
  // (adaptive_layout.h (b)); 4 grades the cells like sqrt(distance); 0: not used. In [0, 64].
  double levelGrowth = 4.0;
  // In [0, 1): shift the grid by at most half a voxel per axis so that axis-aligned re-entrant
  // edges fall as close as they can to this fraction of a voxel above a sample row (their error
  // depends on where they fall between rows; docs/harmonic.md "U prism: why the error is not
  // monotone in N"). The file's transform holds the shift. < 0: the uniform bake's placement
  // (centred on the bounding box), also what a bake routed to the uniform bake gets.
  double alignEdges = -1.0;
  bool grading = true;        // graded demand toward re-entrant edges (cell size ~ r^(1 - mu))
  double gradeVoxels = 4.0;   // c of gradedSegmentDemand: level l at >= c 4^l fine voxels
  double gradeMu = 0.5;
  // Graded refinement toward *every* cage edge (the hat functions' kinks make the field rough as
  // 1 / distance there, re-entrant or not): level l only at >= edgeGradeVoxels 4^l fine voxels
  // from any edge. In [0, 1024]; 0: off.
  double edgeGradeVoxels = 2.5;
  // Level l >= 1 only where the cage is at least thinCells level-l cells thick along each axis
  // (adaptive_layout.h (f): its interior chords between boundary cells are >= thinCells 2^l fine
  // voxels). In [0, 64]; 0: off (measured on the prisms, docs/harmonic.md "U prism: the slot":
  // no layout rule changes their error, which is level 0's).
  int thinCells = 0;
  // The uniform bake's 2x patch at re-entrant edges, in level 0 (adaptive_patch.h; docs/harmonic.md
  // "Adaptive bake: the re-entrant patch").
  bool patch = true;
  // Which edges are re-entrant (minDihedralDegrees, for the grading and the patch) and the patch's
  // radius, overlap and budget are not here: they are HarmonicFileOptions::reentrant, the uniform
  // bake's (cagebake bake --edge-dihedral, --edge-radius, --edge-budget reach both bakes).
  // Bake uniformly (bakeHarmonicFile, version 1) when level-0 leaves would cover at least this
  // share of the active fine cells: thin cages, where the composite solve is slower than the
  // uniform one and no more accurate (> 1: never).
  double uniformCoverage = 0.9;
};

// Checks the adaptive options: Error(Usage, "--levels" | "--band", ...).
void checkAdaptiveBakeOptions(const AdaptiveBakeOptions& adaptive);

// Bakes `cage` adaptively and writes `output` (version 2) atomically. When the layout's level 0
// covers at least adaptive.uniformCoverage of the active cells, it returns bakeHarmonicFile(cage,
// cageName, output, options) instead (a version-1 file, bitwise today's uniform bake) and says so
// through options.note. Same options, errors and exit codes as bakeHarmonicFile (Resources when
// the estimate is over options.maxMemoryBytes, before the solver's hierarchy is allocated;
// CheckFailed for a lane that misses its residual or weights that miss the accuracy check, unless
// allowInexact), plus checkAdaptiveBakeOptions. options.reentrant is read as the uniform bake
// reads it: its minDihedralDegrees picks the edges that adaptive.grading grades toward and
// adaptive.patch refines around, its radius, overlap and budget are the patch's.
// result.write.metadata is the file's; result.write.bake.stats.unknowns the composite unknowns;
// the solver JSON has an "adaptive" object (levels, per-level counts, phase seconds). With
// options.controls (interior control handles, docs/handles.md) the control cage's V + H vertices
// are solved, without the 2x patch, and options.vertices ranges over them (a part's identity
// records the handles as the uniform part's does); plus what loadControlCage throws.
HarmonicFileResult bakeAdaptiveFile(const Cage& cage, const std::string& cageName, const std::string& output,
                                    const HarmonicFileOptions& options, const AdaptiveBakeOptions& adaptive);

// What `cagebake plan --levels L` needs (docs/farm.md): the adaptive bake's block width, edge
// refinement word and memory estimate, from its plan (built, not solved: the bake's setup time
// and memory), or planHarmonicFile's when the bake would be uniform. A partial bake of this
// bake (options.vertices, either format) solves exactly these blocks; with options.controls the
// plan is the control cage's (V + H vertices). Throws what bakeAdaptiveFile throws before its solve.
HarmonicFilePlan planAdaptiveFile(const Cage& cage, const std::string& cageName, const HarmonicFileOptions& options,
                                  const AdaptiveBakeOptions& adaptive);

}  // namespace cagebake
