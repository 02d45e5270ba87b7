#include "python_bake.h"

#include <pybind11/stl.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "cagebake/grids/error.h"
#include "cagebake/runtime/harmonic_bake_file.h"

namespace py = pybind11;

namespace cagebake::python {
namespace {

// The bake's side of the hand-shake: at each safe point the worker publishes its progress and
// waits until the calling thread has called back (so every callback sees every block, and a
// False it returns is seen before the next block starts).
class CallbackInterrupter : public Interrupter {
 public:
  bool wasInterrupted(int) override {
    std::unique_lock<std::mutex> lock(mutex_);
    if (cancel_) return true;
    pending_ = true;
    changed_.notify_all();
    changed_.wait(lock, [&] { return !pending_ || cancel_; });
    return cancel_;
  }
  void progress(int done, int total) {
    std::lock_guard<std::mutex> lock(mutex_);
    done_ = done;
    total_ = total;
  }
  void finished() {
    std::lock_guard<std::mutex> lock(mutex_);
    finished_ = true;
    changed_.notify_all();
  }
  // The calling thread: waits up to `wait` for a safe point or the end. Returns false at the end.
  bool waitForRequest(std::chrono::milliseconds wait, bool& request, int& done, int& total) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait_for(lock, wait, [&] { return finished_ || pending_; });
    request = pending_;
    done = done_;
    total = total_;
    return !finished_;
  }
  void answer(bool cancel) {
    std::lock_guard<std::mutex> lock(mutex_);
    cancel_ = cancel_ || cancel;
    pending_ = false;
    changed_.notify_all();
  }
  bool cancelled() {
    std::lock_guard<std::mutex> lock(mutex_);
    return cancel_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  bool pending_ = false, cancel_ = false, finished_ = false;
  int done_ = 0, total_ = 0;
};

py::dict summary(const std::string& path, const HarmonicFileResult& r, std::vector<std::string> warnings,
                 std::vector<std::string> notes, double seconds) {
  const HarmonicBakeStats& s = r.write.bake.stats;
  const BakeMetadata& m = r.write.metadata;
  py::dict d;
  d["path"] = path;
  d["cage_fingerprint"] = m.cageFingerprint;
  d["resolution"] = m.layout.resolution;
  d["voxel_size"] = m.layout.voxelSize;
  d["dims"] = py::make_tuple(m.layout.dims[0], m.layout.dims[1], m.layout.dims[2]);
  d["unknowns"] = s.unknowns;
  putSolveFigures(d, s);
  d["block_lanes"] = r.blockLanes;
  d["edge_refinement"] = r.edgeRefinement;
  d["estimated_bytes"] = r.estimatedBytes;
  // The written file's (the writer sets the version-2 fields on its own copy of the metadata).
  const BakeMetadata written = readHarmonicBakeMetadata(path);
  d["format_version"] = written.formatVersion;
  d["levels"] = written.levels;
  for (const std::string& w : r.warnings) warnings.push_back(w);
  d["warnings"] = warnings;
  d["notes"] = notes;
  d["seconds"] = seconds;
  return d;
}

}  // namespace

AdaptiveBakeOptions adaptiveOptions(int levels, int band, bool grading, bool edgeRefinement, double edgeGrade,
                                    double levelGrowth) {
  AdaptiveBakeOptions a;  // the CLI's defaults and mapping (cli/adaptive_options.cpp)
  a.levels = levels;
  a.bandWidth = band;
  a.edgeGradeVoxels = edgeGrade;
  a.levelGrowth = levelGrowth;
  a.grading = grading && edgeRefinement;
  a.patch = edgeRefinement;  // as the CLI's --no-edge-refinement: no grading, no 2x patch
  if (levels < 1) throw Error(ExitCode::Usage, "--levels", "must be in [1, 16], got " + std::to_string(levels));
  if (levels > 1) checkAdaptiveBakeOptions(a);
  return a;
}

py::dict bakeToFile(const Cage& cage, const std::string& cageName, std::vector<std::string> warnings,
                    const std::string& path, HarmonicFileOptions options, const py::object& progress, int threads,
                    const AdaptiveBakeOptions& adaptive) {
  if (threads < 0) throw py::value_error("threads must be >= 0 (0: all cores)");
  if (!progress.is_none() && !PyCallable_Check(progress.ptr())) throw py::type_error("progress must be callable or None");
  checkHarmonicFileOptions(path, options);  // usage errors before a thread is started
  CallbackInterrupter interrupter;
  std::vector<std::string> notes;
  interrupter.progress(0, int(cage.vertexCount()));
  options.interrupter = &interrupter;
  options.progress = [&](int done, int total, int) { interrupter.progress(done, total); };
  options.note = [&](const std::string& line) { notes.push_back(line); };  // worker only; read after join
  HarmonicFileResult result;
  std::exception_ptr failure;
  std::optional<py::error_already_set> pythonError;
  const auto start = std::chrono::steady_clock::now();
  {
    py::gil_scoped_release release;
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    std::thread worker([&] {
      try {
        result = adaptive.levels > 1 ? bakeAdaptiveFile(cage, cageName, path, options, adaptive)
                                     : bakeHarmonicFile(cage, cageName, path, options);
      } catch (...) {
        failure = std::current_exception();
      }
      interrupter.finished();
    });
    bool request = false;
    int done = 0, total = int(cage.vertexCount());
    // Every 50 ms at most the calling thread looks at Ctrl-C; at each safe point it calls back.
    while (interrupter.waitForRequest(std::chrono::milliseconds(50), request, done, total)) {
      bool cancel = false;
      {
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) {
          pythonError.emplace();
          cancel = true;
        } else if (request && !progress.is_none() && !pythonError) {
          try {
            const py::object answer = progress(done, total);
            cancel = answer.ptr() == Py_False;
          } catch (py::error_already_set& e) {
            pythonError.emplace(std::move(e));
            cancel = true;
          }
        }
      }
      if (request || cancel) interrupter.answer(cancel);
    }
    worker.join();
  }
  if (pythonError) {
    // Ctrl-C after the bake's last safe point: it was written, but the caller is told it was
    // interrupted, so it is removed (a raised bake never leaves a file).
    if (!failure) std::remove(path.c_str());
    throw std::move(*pythonError);
  }
  if (failure) std::rethrow_exception(failure);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary(path, result, std::move(warnings), std::move(notes), seconds);
}

}  // namespace cagebake::python
