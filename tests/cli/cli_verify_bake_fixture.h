// The fixture of the `verify BAKE.vdb` tests: small bakes made with the real binary (resolution
// 16-24, a fraction of a second each), defective copies (verify_bake_defects.h), and the
// failure lines of a run.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "cli_fixtures.h"
#include "verify_bake_defects.h"

namespace cagebake_cli_test {

// An L-shaped prism (non-convex: mean value coordinates go negative in it), 12 vertices,
// 20 triangles, outward: the L (0,0) (2,0) (2,1) (1,1) (1,2) (0,2) extruded over z in [0, 1].
inline TestMesh lPrism() {
  TestMesh m;
  const double xy[6][2] = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  for (int z = 0; z < 2; ++z)
    for (const auto& p : xy) m.vertices.push_back({p[0], p[1], double(z)});
  for (int k = 1; k < 5; ++k) {
    m.faces.push_back({6, 6 + k, 6 + k + 1});  // top, +z
    m.faces.push_back({0, k + 1, k});          // bottom, -z
  }
  for (int i = 0; i < 6; ++i) {
    const int j = (i + 1) % 6;
    m.faces.push_back({i, j, j + 6});
    m.faces.push_back({i, j + 6, i + 6});
  }
  return m;
}

class CliVerifyBake : public CliTest {
 protected:
  // Bakes `cage` (written as <name>.obj) to <name>.vdb: the uniform (version-1) bake unless
  // `extra` gives --levels, whatever the default bake is (the planted defects name v1's grids).
  std::string bake(const std::string& name, int resolution, const TestMesh& cage = unitCube(),
                   const std::vector<std::string>& extra = {}) {
    const std::string obj = input(name + ".obj", cage.obj()), out = path(name + ".vdb");
    std::vector<std::string> args = {"bake", obj, "-o", out, "--resolution", std::to_string(resolution), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    if (std::find(extra.begin(), extra.end(), "--levels") == extra.end()) args.insert(args.end(), {"--levels", "1"});
    const RunResult r = runCagebake(args);
    EXPECT_EQ(r.exitCode, 0) << "setup bake failed\n" << r.describe();
    return out;
  }
  // `planted` (optional) gets the spec as planted (ScaleBandValue: the sample it changed).
  std::string defective(const std::string& good, const std::string& name, DefectSpec spec, DefectSpec* planted = nullptr) {
    plantBakeDefect(good, path(name), spec);
    if (planted) *planted = spec;
    return path(name);
  }
  static std::vector<std::string> checkFailures(const RunResult& r) {
    std::vector<std::string> failures;
    for (const std::string& line : splitLines(r.err))
      if (startsWith(line, "cagebake: check failed: ")) failures.push_back(line);
    return failures;
  }
  // The failure line mentioning `check` ("partition of unity: ..."), or "".
  static std::string failureOf(const RunResult& r, const std::string& check) {
    for (const std::string& line : checkFailures(r))
      if (line.find(": " + check + ": ") != std::string::npos) return line;
    return {};
  }
};

}  // namespace cagebake_cli_test
