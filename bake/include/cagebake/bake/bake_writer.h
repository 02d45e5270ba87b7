// A harmonic bake written to one self-describing .vdb (docs/formats.md "Bake"): runs
// bakeHarmonic, turns each vertex's values into a weight grid as it is solved, adds cage.sdf
// and the metadata, and writes atomically. Deterministic: the same cage and options give a
// bitwise-identical file for any thread count (timings stay out of the file; OpenVDB's random
// file UUID is replaced by one derived from the file's contents).
#pragma once

#include <string>

#include "cagebake/bake/cage_sdf.h"
#include "cagebake/bake/harmonic_bake.h"
#include "cagebake/grids/bake_file.h"

namespace cagebake {

struct BakeWriteOptions {
  HarmonicBakeOptions bake;
  double pruneTolerance = 1e-9;  // |w| below it is not stored
  bool allowInexact = false;     // write even if a vertex misses the residual target
  std::string toolVersion;
  // A partial bake of cage vertices bake.firstVertex..bake.lastVertex (partial_bake.h): no
  // accuracy check (the merge makes it), cage.sdf only with vertex 0, cagebake.part_* metadata.
  bool partial = false;
  std::string partBake;  // partBakeIdentity(...)
  // Append the table section (docs/formats.md "Table section"): bind maps the opened bake's
  // sample table from it instead of decoding the weight grids; the file grows by rows x V x 4
  // bytes (the Ogre at 128: 51 -> 116 MB).
  bool writeTable = true;
};

struct BakeWriteResult {
  HarmonicBake bake;
  BakeMetadata metadata;
  SignFixes signFixes;
  double secondsGrids = 0.0;  // building the weight grids from the solved values
  double secondsSdf = 0.0, secondsWrite = 0.0;
  double secondsTrailer = 0.0;  // of secondsWrite: the table section, or a part's part table
  std::string inexactMessage;  // set when a vertex missed its target and allowInexact wrote anyway
};

// The solver statistics as JSON text (what the file's cagebake.solver_stats holds; no timings;
// keys in the order of docs/formats.md; written with nlohmann-json: integers exact, doubles in
// the shortest text that reads back to the same double, locale-independent). Throws nothing but
// std::bad_alloc.
std::string solverStatsJson(const HarmonicBake& bake, const SignFixes& fixes);

// The checks a solved bake (w.bake) passes before it is written: every vertex reached the
// residual target (options.bake.tolerance x residualFactor), and at every interior sample
// |sum w - 1| <= tolerance and |sum w v - x| <= 10 tolerance x diagonal. Throws
// Error(CheckFailed, cagePath, ...) naming the worst vertex, or the worst errors; with
// options.allowInexact, sets w.inexactMessage to the same text instead.
void checkBakeSolution(const Cage& cage, const std::string& cagePath, const BakeWriteOptions& options, BakeWriteResult& w);

// w.metadata's rest cage, fingerprint, tool version, tolerances and the figures of the solve
// w.bake, with statsJson = solverStatsJson(w.bake, w.signFixes); the layout is the caller's.
void fillBakeMetadata(const Cage& cage, const BakeWriteOptions& options, BakeWriteResult& w);

// Throws Error(DataError, cagePath, ...) when the voxel size is below OpenVDB's smallest or no
// sample lies inside the cage; Error(CheckFailed, cagePath, ...) naming the worst vertex when a
// vertex misses its target, or when the weights miss the accuracy check (unless allowInexact);
// Error(Internal) on a non-finite weight; Error(CannotCreate, output) when the file cannot be
// written; whatever bakeHarmonic throws. Nothing is left at `output` on any failure.
BakeWriteResult writeHarmonicBake(const Cage& cage, const std::string& cagePath, const std::string& output,
                                  const BakeWriteOptions& options);

}  // namespace cagebake
