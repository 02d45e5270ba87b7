#include "cli_support.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "cagebake/bake/bake_pipeline.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/number_text.h"
#include "cagebake/grids/posed_cage.h"

namespace cagebake::cli {

void addCommonOptions(CLI::App& app, CommonOptions& options) {
  app.add_option("--threads", options.threads, "Worker threads (default: all cores)")->check(CLI::Range(1, 4096));
  app.add_flag("--quiet", options.quiet, "No progress display, warnings or summary");
  app.add_flag("--json", options.json, "Print a machine-readable summary on stdout at the end");
}

CLI::Validator finiteNumber(double lowest) {
  const std::string bound = std::isfinite(lowest) ? " >= " + formatDouble(lowest, 6) : std::string();
  const std::string rule = std::string("a finite number") + bound;
  return CLI::Validator(
      [lowest, rule](std::string& text) -> std::string {
        double value = 0.0;  // C-locale syntax whatever the process locale (number_text.h)
        if (!parseDouble(text, value) || !std::isfinite(value) || value < lowest)
          return "must be " + rule + ", got '" + text + "'";
        return {};
      },
      std::string("FINITE") + bound);
}

std::unique_ptr<tbb::global_control> limitThreads(const CommonOptions& options) {
  if (options.threads <= 0) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, options.threads);
}

void warn(const CommonOptions& options, const std::string& file, const std::string& message) {
  if (!options.quiet) std::cerr << "cagebake: warning: " << file << ": " << message << "\n";
}

PolygonMesh readMeshAndWarn(const CommonOptions& options, const std::string& path) {
  MeshReadReport report;
  PolygonMesh mesh = readMesh(path, &report);
  for (const std::string& w : report.warnings) warn(options, path, w);
  return mesh;
}

Cage loadCageAndWarn(const CommonOptions& options, const std::string& path) {
  MeshReadReport report;
  Cage cage = loadCage(path, &report);
  for (const std::string& w : report.warnings) warn(options, path, w);
  return cage;
}

// The posed cage must have the rest cage's topology (same vertex count; when it has faces,
// the same oriented triangles, its polygons in any order and each starting at any of its
// vertices: posed_cage.h). A point list supplies positions only. Deformation uses the rest
// triangles with the posed positions, so a reordered posed cage deforms bitwise as the rest
// order does.
std::vector<Vec3> loadPosedCage(const CommonOptions& common, const std::string& path, const BoundWeights& bound,
                                const std::vector<Vec3>& handles) {
  PolygonMesh posed = readMeshAndWarn(common, path);
  posed.points.insert(posed.points.end(), handles.begin(), handles.end());  // docs/handles.md
  const std::size_t nv = bound.cageVertices.size();
  if (posed.points.size() != nv)
    throw Error(ExitCode::DataError, path,
                "posed cage has " + std::to_string(posed.points.size() - handles.size()) + " vertices" +
                    (handles.empty() ? "" : " plus " + std::to_string(handles.size()) + " posed handle vertices") +
                    ", the rest cage has " + std::to_string(nv) + " (control vertices: the cage's, then any handles')",
                "pose the cage the weights were bound to; a bake with control handles also needs --controls POSED_HANDLES");
  if (posed.faceCount() > 0) {
    if (!samePosedTopology(posed, nv, bound.cageTriangles))
      throw Error(ExitCode::DataError, path,
                  "posed cage topology differs from the rest cage (fingerprint " +
                      topologyFingerprint(nv, triangulate(posed).triangles) + ", expected " +
                      topologyFingerprint(nv, bound.cageTriangles) + ")",
                  "pose the cage the weights were bound to, moving vertices only (its polygons may be listed in "
                  "any order, each from any of its vertices)");
  }
  return posed.points;
}

void say(const CommonOptions& options, const std::string& message) {
  if (!options.quiet && !options.json) std::cout << message << "\n";
}

void printJson(const CommonOptions& options, const nlohmann::json& summary) {
  if (options.json) std::cout << summary.dump(2) << "\n";
}

std::string hintWithFlags(const Error& e) {
  if (e.hint().empty()) return {};
  std::string flags;
  for (const std::string& o : e.options()) flags += (flags.empty() ? "--" : ", --") + o;
  return flags.empty() ? e.hint() : e.hint() + " (" + flags + ")";
}

bool hasExtension(const std::string& path, const std::string& ext) {
  if (path.size() <= ext.size()) return false;
  const std::size_t start = path.size() - ext.size();
  if (path[start - 1] != '.') return false;
  for (std::size_t i = 0; i < ext.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(path[start + i])) != ext[i]) return false;
  return true;
}

Progress::Progress(const CommonOptions& options, std::string label, std::size_t total, std::string detailUnit)
    : label_(std::move(label)), detailUnit_(std::move(detailUnit)), total_(total) {
  if (options.quiet || !isatty(STDERR_FILENO) || total == 0) return;
  thread_ = std::thread([this] {
    while (!stop_.load()) {
      const std::size_t done = done_.load();
      const long detail = detail_.load();
      if (detail >= 0)
        std::fprintf(stderr, "\r%s: %3.0f%% (%zu/%zu), %ld %s  ", label_.c_str(), 100.0 * done / total_, done, total_,
                     detail, detailUnit_.c_str());
      else
        std::fprintf(stderr, "\r%s: %3.0f%% (%zu/%zu)", label_.c_str(), 100.0 * done / total_, done, total_);
      std::fflush(stderr);
      for (int i = 0; i < 10 && !stop_.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (finished_.load())
      std::fprintf(stderr, "\r%s: done%*s\n", label_.c_str(), static_cast<int>(detailUnit_.size()) + 34, "");
    else
      std::fprintf(stderr, "\r%*s\r", static_cast<int>(label_.size() + detailUnit_.size()) + 40, "");
  });
}

Progress::~Progress() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

HarmonicFileOptions harmonicFileOptionsOf(const SolveOptions& o) {
  HarmonicFileOptions options;
  options.resolution = o.resolution;
  options.tolerance = o.tolerance;
  options.maxIterations = o.maxIterations;
  options.prune = o.prune;
  options.allowInexact = o.allowInexact;
  options.edgeRefinement = !o.noEdgeRefinement;
  options.reentrant = o.reentrant;
  return options;
}

}  // namespace cagebake::cli
