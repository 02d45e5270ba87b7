// Shared CLI plumbing: common options, messages, progress display, sizes.
#pragma once

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>
#include <nlohmann/json.hpp>

#include "cagebake/grids/byte_size.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "cagebake/bake/bake_domain.h"
#include "cagebake/bake/reentrant_patch.h"
#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh.h"
#include "cagebake/grids/weights.h"

namespace cagebake {
struct HarmonicFileOptions;  // bake/bake_pipeline.h
}

namespace cagebake::cli {

// --threads, --quiet, --json: present on every subcommand.
struct CommonOptions {
  int threads = 0;  // 0: all cores
  bool quiet = false;
  bool json = false;
};
void addCommonOptions(CLI::App& app, CommonOptions& options);

// A check for floating-point options: the value must be a finite number >= lowest (CLI11's
// Range lets NaN through, and infinity passes an unbounded one). Usage error (64) otherwise:
// "--max-unity-error: must be a finite number >= 0, got 'nan'".
CLI::Validator finiteNumber(double lowest = -HUGE_VAL);
// Caps TBB's worker count for the lifetime of the returned object (null: no cap).
std::unique_ptr<tbb::global_control> limitThreads(const CommonOptions& options);

// "cagebake: warning: <file>: <message>" unless quiet.
void warn(const CommonOptions& options, const std::string& file, const std::string& message);
// readMesh / loadCage (mesh_io.h) that print what the read skipped (an OBJ's statements
// cagebake does not use) as "cagebake: warning: <file>: ..." unless quiet.
PolygonMesh readMeshAndWarn(const CommonOptions& options, const std::string& path);
Cage loadCageAndWarn(const CommonOptions& options, const std::string& path);
// A posed cage for `bound`'s rest cage: the same vertex count and, when it has faces, the same
// oriented triangles (in any order, each from any vertex: posed_cage.h). DataError otherwise.
// `handles`: posed control handle vertices (docs/handles.md), appended after the cage's.
std::vector<Vec3> loadPosedCage(const CommonOptions& common, const std::string& path, const BoundWeights& bound,
                                const std::vector<Vec3>& handles = {});
// A one-line human summary on stdout, unless --quiet or --json.
void say(const CommonOptions& options, const std::string& message);
// The --json summary on stdout.
void printJson(const CommonOptions& options, const nlohmann::json& summary);

// An error's hint with the options it names as flags: "<hint> (--a, --b)" ("" without a hint).
std::string hintWithFlags(const Error& e);

// True when `path` ends in "." + ext (case-insensitive).
bool hasExtension(const std::string& path, const std::string& ext);

// --max-memory sizes (grids/byte_size.h): parseBytes, defaultMemoryLimit, formatBytes.
using cagebake::defaultMemoryLimit;
using cagebake::formatBytes;
using cagebake::parseBytes;

// The solver options `bake` takes and `plan` forwards to every part (docs/cli.md).
struct SolveOptions {
  int resolution = kDefaultResolution;  // bake_domain.h
  double tolerance = 1e-6;
  int maxIterations = 200;
  double prune = 1e-9;
  bool allowInexact = false;
  bool noEdgeRefinement = false;
  ReentrantPatchOptions reentrant;  // --edge-dihedral, --edge-radius, --edge-budget
};
// Those options as the pipeline's (bake_pipeline.h); the rest of HarmonicFileOptions (memory
// limit, tool version, vertices, callbacks) keeps its default. Throws nothing.
HarmonicFileOptions harmonicFileOptionsOf(const SolveOptions& o);

// Shows "label: 45% (n/total)" on stderr while alive, only when stderr is a terminal and
// not --quiet. The worker advances counter(); the display thread polls it.
class Progress {
 public:
  // detailUnit: when set, the display also shows detail() followed by it (e.g. "iterations").
  Progress(const CommonOptions& options, std::string label, std::size_t total, std::string detailUnit = {});
  ~Progress();
  std::atomic<std::size_t>* counter() { return &done_; }
  std::atomic<long>* detail() { return &detail_; }
  // The work completed: the display ends with "done" (otherwise it is just cleared).
  void finish() { finished_ = true; }

 private:
  std::atomic<std::size_t> done_{0};
  std::atomic<bool> stop_{false}, finished_{false};
  std::atomic<long> detail_{-1};
  std::string label_;
  std::string detailUnit_;
  std::size_t total_;
  std::thread thread_;
};

// Seconds since construction.
class Stopwatch {
 public:
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// Subcommand registration: each returns the exit code through the callback's result.
void registerBind(CLI::App& app, int& exitCode);
void registerDeform(CLI::App& app, int& exitCode);
void registerInfo(CLI::App& app, int& exitCode);
void registerVerify(CLI::App& app, int& exitCode);
void registerBake(CLI::App& app, int& exitCode);
void registerExport(CLI::App& app, int& exitCode);
void registerMerge(CLI::App& app, int& exitCode);  // docs/farm.md
void registerPlan(CLI::App& app, int& exitCode);

}  // namespace cagebake::cli
