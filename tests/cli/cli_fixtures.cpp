#include "cli_fixtures.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <thread>

namespace cagebake_cli_test {

std::string TestMesh::obj() const {
  std::ostringstream s;
  s.precision(17);
  for (const Point& p : vertices) s << "v " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  for (const auto& f : faces) {
    s << 'f';
    for (int v : f) s << ' ' << v + 1;
    s << '\n';
  }
  return s.str();
}

std::string TestMesh::off() const {
  std::ostringstream s;
  s.precision(17);
  s << "OFF\n" << vertices.size() << ' ' << faces.size() << " 0\n";
  for (const Point& p : vertices) s << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  for (const auto& f : faces) {
    s << f.size();
    for (int v : f) s << ' ' << v;
    s << '\n';
  }
  return s.str();
}

std::string TestMesh::xyz() const { return xyzText(vertices); }

TestMesh unitCube() {
  TestMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  m.faces = {{0, 2, 1}, {0, 3, 2},   // z = 0 (normal -z)
             {4, 5, 6}, {4, 6, 7},   // z = 1
             {0, 1, 5}, {0, 5, 4},   // y = 0
             {1, 2, 6}, {1, 6, 5},   // x = 1
             {2, 3, 7}, {2, 7, 6},   // y = 1
             {3, 0, 4}, {3, 4, 7}};  // x = 0
  return m;
}

TestMesh tetrahedron() {
  TestMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

TestMesh flipped(TestMesh mesh) {
  for (auto& f : mesh.faces) std::reverse(f.begin(), f.end());
  return mesh;
}

TestMesh scaled(TestMesh mesh, double s) {
  for (Point& p : mesh.vertices)
    for (double& c : p) c *= s;
  return mesh;
}

std::vector<Point> insideCubePoints() {
  return {{0.5, 0.5, 0.5}, {0.3, 0.7, 0.1}, {0.9, 0.2, 0.6}, {0.1, 0.1, 0.9}, {0.7, 0.35, 0.45}};
}

std::vector<Point> cubeGridPoints(int n) {
  std::vector<Point> points;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        points.push_back({(i + 0.5) / n, (j + 0.5) / n, (k + 0.5) / n});
  return points;
}

std::string xyzText(const std::vector<Point>& points) {
  std::ostringstream s;
  s.precision(17);
  for (const Point& p : points) s << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  return s.str();
}

double maxDifference(const std::vector<Point>& a, const std::vector<Point>& b) {
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double d = std::abs(a[i][k] - b[i][k]);
      if (!(d <= worst)) worst = d;  // NaN propagates as the worst
    }
  return worst;
}

std::string CliTest::input(const std::string& name, const std::string& contents) {
  const std::string p = dir_.file(name);
  writeFile(p, contents);
  return p;
}

RunResult CliTest::run(const std::vector<std::string>& args, const std::vector<std::string>& env, ChildLimit limit) {
  before_ = dir_.entries();
  return runCagebake(args, env, limit);
}

pid_t CliTest::startPausedBeforeCommit(const std::vector<std::string>& args, const std::string& prefix) {
  std::vector<std::string> storage = {cagebakeBinary()};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    ADD_FAILURE() << "fork failed";
    return -1;
  }
  if (pid == 0) {
    setenv("CAGEBAKE_TEST_PAUSE_BEFORE_COMMIT", "30", 1);
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, STDOUT_FILENO);
    dup2(null, STDERR_FILENO);
    execv(argv[0], argv.data());
    _exit(127);
  }
  for (int i = 0; i < 600; ++i) {
    for (const std::string& e : dir_.entries())
      if (e.rfind(prefix, 0) == 0) return pid;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ADD_FAILURE() << "no entry starting with '" << prefix << "' appeared (the command never reached its write)";
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return -1;
}

std::string CliTest::cubeCage() { return input("cube.obj", unitCube().obj()); }
std::string CliTest::insideModel() { return input("model.xyz", xyzText(insideCubePoints())); }

std::string CliTest::boundWeights(const std::string& method) {
  const std::string w = path(method + ".cbw");
  const RunResult r = runCagebake({"bind", cubeCage(), insideModel(), "-o", w, "--method", method});
  EXPECT_EQ(r.exitCode, 0) << "setup bind failed\n" << r.describe();
  EXPECT_TRUE(fileExists(w));
  return w;
}

void CliTest::expectError(const RunResult& r, int code, const std::string& file,
                          std::initializer_list<std::string> phrases) {
  EXPECT_FALSE(r.signaled) << r.describe();
  EXPECT_EQ(r.exitCode, code) << r.describe();
  const std::vector<std::string> lines = splitLines(r.err);
  ASSERT_GE(lines.size(), 1u) << "no error message on stderr\n" << r.describe();
  EXPECT_LE(lines.size(), 2u) << "stderr must be one error line plus at most one hint line\n" << r.describe();
  EXPECT_TRUE(startsWith(lines[0], "cagebake: error: ")) << r.describe();
  // A message is for reading: a long one means raw data (a damaged length field) leaked into it.
  EXPECT_LE(lines[0].size(), 600u) << "error line of " << lines[0].size() << " characters\n" << lines[0].substr(0, 600);
  const bool printable = std::all_of(lines[0].begin(), lines[0].end(), [](char c) { return c >= 0x20 && c < 0x7f; });
  EXPECT_TRUE(printable) << "error line has bytes outside printable ASCII: " << lines[0].substr(0, 600);
  if (!file.empty()) {
    EXPECT_NE(lines[0].find(file), std::string::npos) << "error does not name " << file << "\n" << r.describe();
  }
  for (const std::string& phrase : phrases)
    EXPECT_TRUE(containsNoCase(lines[0], phrase)) << "error does not mention '" << phrase << "'\n" << r.describe();
  if (lines.size() == 2) {
    EXPECT_TRUE(startsWith(lines[1], "hint: ")) << r.describe();
  }
  expectNoNewFiles();
}

void CliTest::expectNoNewFiles() {
  const std::set<std::string> after = dir_.entries();
  std::vector<std::string> added;
  std::set_difference(after.begin(), after.end(), before_.begin(), before_.end(), std::back_inserter(added));
  std::string list;
  for (const std::string& a : added) list += "  " + a + "\n";
  EXPECT_TRUE(added.empty()) << "files left behind by a failed run:\n" << list;
}

}  // namespace cagebake_cli_test
