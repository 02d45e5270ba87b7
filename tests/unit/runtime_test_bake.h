// Harmonic bakes for the runtime tests, written by the library's writeHarmonicBake (what
// `cagebake bake` runs) under a per-process temporary directory and opened once per
// (cage, resolution). OpenVDB-free interface; runtime_test_bake.cpp is the one test file with
// OpenVDB headers.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cagebake/grids/cage.h"
#include "cagebake/grids/error.h"
#include "cagebake/runtime/harmonic_bake_file.h"

namespace cagebake::testing {

struct TestBake {
  std::string path;                  // the .vdb
  Cage cage;
  HarmonicBakeFile file;             // opened with keepGrids
  std::vector<std::int64_t> valued;  // the bake's valued samples (flat indices, sorted)
  std::vector<std::uint8_t> band;    // per valued sample: 1 for exterior band samples
};

// The bake of `mesh` at `resolution`, made on first use and kept for the process.
const TestBake& testBake(const std::string& name, const TriangleMesh& mesh, int resolution);

// Writes a bake of `cage` to `path`; returns the path.
std::string writeTestBake(const Cage& cage, int resolution, const std::string& path);

// Bakes with one defect, for the refusal tests (checksums made to match except for
// FlippedValue, so that each defect is what the reader meets).
enum class BakeDamage {
  NoMetadata, MissingWeightGrid, DoubleWeightGrid, ShiftedTransform, ExtraGrid, InsideWithoutWeights, FlippedValue
};
std::string writeDamagedBake(const Cage& cage, int resolution, const std::string& path, BakeDamage damage);

// HarmonicBakeFile::open(path)'s exit code (Success when it opens) and its error's text.
ExitCode openError(const std::string& path, std::string* message);

// A per-process temporary directory (removed at exit).
const std::string& testTempDir();

// The value the weight grid of `vertex` holds at sample (i, j, k), read with OpenVDB.
float storedWeight(const TestBake& bake, std::size_t vertex, int i, int j, int k);
// Trilinear cage.sdf at x sampled by OpenVDB's BoxSampler (world space).
double vdbSignedDistance(const TestBake& bake, const Vec3& x);

}  // namespace cagebake::testing
