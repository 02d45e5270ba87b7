// cagebake_bench_mesh_read [FILE ...] [--repeat N] [--no-baseline]
//
// Times cagebake::readMesh (reading the file, parsing, the finiteness and range checks) on each
// FILE (default: the QMVC Ogre.obj, 1.8 MB, and the big grid meshes that
// tests/bench/make_big_mesh.py writes into build/bench-meshes when they are there) and prints
// one table: file, MB, vertices, faces, best wall seconds of N repeats, MB/s of wall time and
// of CPU time (the process's user + system time; equal to wall on an idle machine, since
// reading is single-threaded), and the baseline
// measured in the same run on the same file: OpenMesh 9's own reader (IO::read_mesh into a
// PolyMesh, floats) for .obj/.off, a std::ifstream >> x >> y >> z loop for .xyz.
//
// Then writing weights (writeWeightsCsv against the ofstream << double loop it replaced, and
// the binary writeWeightsFile) for weights shaped like the Ogre's MVC bind.
//
// Generate the big meshes first (about 20 s):
//   /usr/bin/python3 tests/bench/make_big_mesh.py build/bench-meshes
// Not registered with ctest (conventions.md, "Benchmarks").
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <locale>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "bench_main.h"
#include "cagebake/grids/error.h"
#include "cagebake/grids/mesh_io.h"
#include "cagebake/grids/weights_file.h"

#ifndef CAGEBAKE_BENCH_DATA_DIR
#define CAGEBAKE_BENCH_DATA_DIR "."
#endif
#ifndef CAGEBAKE_BENCH_MESH_DIR
#define CAGEBAKE_BENCH_MESH_DIR "bench-meshes"
#endif
#ifndef CAGEBAKE_BENCH_BUILD_TYPE
#define CAGEBAKE_BENCH_BUILD_TYPE "unknown"
#endif

namespace {

using namespace cagebake;

double cpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Best wall time of `repeat` calls of f, in seconds; `cpu` gets the best CPU time (user +
// system of this process: on a shared machine the wall time includes waiting for a core).
double bestOf(int repeat, const std::function<void()>& f, double* cpu = nullptr) {
  double best = HUGE_VAL, bestCpu = HUGE_VAL;
  for (int r = 0; r < repeat; ++r) {
    const double c0 = cpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    bestCpu = std::min(bestCpu, cpuSeconds() - c0);
  }
  if (cpu) *cpu = bestCpu;
  return best;
}

bool exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

double fileBytes(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? double(st.st_size) : 0.0;
}

std::string extension(const std::string& path) {
  const auto dot = path.find_last_of('.');
  return dot == std::string::npos ? "" : path.substr(dot + 1);
}

struct OpenMeshTraits : OpenMesh::DefaultTraits {};
using OMPolyMesh = OpenMesh::PolyMesh_ArrayKernelT<OpenMeshTraits>;

// The baseline reader; returns the number of vertices it read (so nothing is optimised away).
std::size_t baselineRead(const std::string& path) {
  if (extension(path) == "xyz") {
    std::ifstream in(path);
    in.imbue(std::locale::classic());
    std::size_t n = 0;
    double x, y, z;
    while (in >> x >> y >> z) ++n;
    return n;
  }
  OMPolyMesh mesh;
  if (!OpenMesh::IO::read_mesh(mesh, path)) return 0;
  return mesh.n_vertices();
}

// Dense weights shaped like the Ogre's mean value bind (26,155 points x 118 cage vertices),
// values in (0, 1) that need all 17 digits.
BoundWeights ogreShapedWeights() {
  BoundWeights w;
  w.method = WeightMethod::MeanValue;
  w.cageVertices.assign(118, Vec3{0, 0, 0});
  w.cageTriangles.assign(232, Triangle{0, 1, 2});
  w.cageFingerprint = "0123456789abcdef";
  w.model.points.assign(26155, Vec3{0.5, 0.25, 0.125});
  std::vector<double> row(118);
  for (std::size_t p = 0; p < w.model.points.size(); ++p) {
    double sum = 0;
    for (std::size_t i = 0; i < row.size(); ++i) sum += row[i] = 1.0 / double(1 + (p * 7 + i * 13) % 97);
    for (double& v : row) v /= sum;
    w.vertexWeights.appendDense(row.data(), row.size());
    w.faceWeights.offsets.push_back(0);
    w.pointFlags.push_back(0);
  }
  return w;
}

// The CSV writer as it was: an ofstream with precision(17) and operator<< per value.
void streamCsv(const std::string& path, const BoundWeights& w) {
  std::ofstream out(path);
  const std::size_t nv = w.cageVertices.size();
  for (std::size_t i = 0; i < nv; ++i) out << (i ? "," : "") << 'w' << i;
  out << '\n';
  out.precision(17);
  std::vector<double> row(nv);
  for (std::size_t p = 0; p < w.model.points.size(); ++p) {
    std::fill(row.begin(), row.end(), 0.0);
    for (auto k = w.vertexWeights.offsets[p]; k < w.vertexWeights.offsets[p + 1]; ++k)
      row[w.vertexWeights.columns[k]] = w.vertexWeights.values[k];
    for (std::size_t c = 0; c < row.size(); ++c) out << (c ? "," : "") << row[c];
    out << '\n';
  }
}

void writerRows(int repeat, const std::string& dir) {
  const BoundWeights w = ogreShapedWeights();
  const std::string csv = dir + "/bench_weights.csv", old = dir + "/bench_weights_stream.csv", cbw = dir + "/bench_weights.cbw";
  double c = NAN, cb = NAN, cw = NAN;
  const double t = bestOf(repeat, [&] { writeWeightsCsv(csv, w); }, &c);
  const double tb = bestOf(repeat, [&] { streamCsv(old, w); }, &cb);
  const double tw = bestOf(repeat, [&] { writeWeightsFile(cbw, w); }, &cw);
  const double mb = fileBytes(csv) / 1e6, mbw = fileBytes(cbw) / 1e6;
  std::printf("\nwriting weights shaped like the Ogre's MVC bind (26155 x 118, dense), best of %d\n", repeat);
  std::printf("%-40s %8s %8s %8s %8s | %-22s %8s %8s %7s\n", "writer", "MB", "seconds", "MB/s", "MB/cpu-s", "baseline",
              "MB/s", "MB/cpu-s", "speedup");
  std::printf("%-40s %8.2f %8.4f %8.1f %8.1f | %-22s %8.1f %8.1f %6.1fx\n", "writeWeightsCsv (to_chars)", mb, t, mb / t,
              mb / c, "ofstream << double", fileBytes(old) / 1e6 / tb, fileBytes(old) / 1e6 / cb, tb / t);
  std::printf("%-40s %8.2f %8.4f %8.1f %8.1f |\n", "writeWeightsFile (binary)", mbw, tw, mbw / tw, mbw / cw);
  std::printf("(the CSV files are %s)\n", fileBytes(csv) == fileBytes(old) ? "the same size" : "NOT the same size");
  for (const std::string& p : {csv, old, cbw}) std::remove(p.c_str());
}

int run(int argc, char** argv) {
  int repeat = 3;
  bool baseline = true;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--no-baseline")) baseline = false;
    else files.push_back(argv[i]);
  }
  if (files.empty()) {
    files.push_back(std::string(CAGEBAKE_BENCH_DATA_DIR) + "/Ogre.obj");
    for (const char* name : {"big.obj", "big.off", "big.xyz"}) {
      const std::string p = std::string(CAGEBAKE_BENCH_MESH_DIR) + "/" + name;
      if (exists(p)) files.push_back(p);
      else std::printf("(%s missing: run tests/bench/make_big_mesh.py %s)\n", p.c_str(), CAGEBAKE_BENCH_MESH_DIR);
    }
  }
  std::printf("cagebake_bench_mesh_read (%s build), best of %d\n", CAGEBAKE_BENCH_BUILD_TYPE, repeat);
  std::printf("%-40s %8s %10s %10s %8s %8s %8s | %-22s %8s %8s %7s\n", "file", "MB", "vertices", "faces", "seconds",
              "MB/s", "MB/cpu-s", "baseline", "MB/s", "MB/cpu-s", "speedup");
  for (const std::string& path : files) {
    const double mb = fileBytes(path) / 1e6;
    PolygonMesh mesh;
    double c = NAN, cb = NAN;
    const double t = bestOf(repeat, [&] { mesh = readMesh(path); }, &c);
    double tb = NAN;
    std::size_t nb = 0;
    if (baseline) tb = bestOf(repeat, [&] { nb = baselineRead(path); }, &cb);
    const std::string name = path.size() > 40 ? "..." + path.substr(path.size() - 37) : path;
    const char* base = extension(path) == "xyz" ? "ifstream >> double" : "OpenMesh IO::read_mesh";
    std::printf("%-40s %8.2f %10zu %10zu %8.4f %8.1f %8.1f | %-22s %8.1f %8.1f %6.1fx\n", name.c_str(), mb,
                mesh.points.size(), mesh.faceCount(), t, mb / t, mb / c, base, mb / tb, mb / cb, tb / t);
    if (baseline && nb != mesh.points.size())
      std::printf("  (baseline read %zu vertices, cagebake %zu)\n", nb, mesh.points.size());
  }
  writerRows(repeat, CAGEBAKE_BENCH_MESH_DIR);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return cagebake::bench::guardedMain("cagebake_bench_mesh_read", run, argc, argv); }
