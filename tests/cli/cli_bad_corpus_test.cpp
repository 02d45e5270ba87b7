// The bad-input corpus (tests/data/bad/README.md): every case gets its documented exit code and
// a one-line message naming the file, and leaves nothing behind.
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

struct CorpusCase {
  std::string file;
  int code = 0;
  std::string phrase;
  std::vector<std::string> args;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

std::vector<CorpusCase> readCases(const std::string& path) {
  std::vector<CorpusCase> cases;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (trim(line).empty() || trim(line)[0] == '#') continue;
    std::vector<std::string> fields;
    std::size_t start = 0, bar;
    while ((bar = line.find(" | ", start)) != std::string::npos) {
      fields.push_back(trim(line.substr(start, bar - start)));
      start = bar + 3;
    }
    fields.push_back(trim(line.substr(start)));
    if (fields.size() != 4) continue;
    CorpusCase c{fields[0], std::stoi(fields[1]), fields[2], {}};
    std::istringstream words(fields[3]);
    for (std::string w; words >> w;) c.args.push_back(w);
    cases.push_back(c);
  }
  return cases;
}

class CliBadCorpus : public CliTest {};

TEST_F(CliBadCorpus, EveryFileGetsItsCodeAndAOneLineMessage) {
  const std::string dir = CAGEBAKE_BAD_CORPUS;
  const auto cases = readCases(dir + "/cases.txt");
  ASSERT_GE(cases.size(), 25u);
  const std::string cube = cubeCage(), model = insideModel(), weights = boundWeights();
  for (const CorpusCase& c : cases) {
    SCOPED_TRACE(c.file);
    const std::string file = dir + "/" + c.file;
    ASSERT_TRUE(fileExists(file)) << file;
    const std::string before = readFile(file);
    std::vector<std::string> args;
    for (std::string a : c.args) {
      for (const auto& [key, value] : std::vector<std::pair<std::string, std::string>>{
               {"{file}", file}, {"{cube}", cube}, {"{model}", model}, {"{weights}", weights}, {"{out}", path("out")}}) {
        const auto at = a.find(key);
        if (at != std::string::npos) a.replace(at, key.size(), value);
      }
      args.push_back(a);
    }
    expectError(run(args), c.code, c.file, {c.phrase});
    EXPECT_EQ(readFile(file), before) << "the input was modified";
  }
}

TEST_F(CliBadCorpus, OutputIntoAMissingOrReadOnlyDirectory) {
  const std::string cube = cubeCage(), model = insideModel();
  expectError(run({"bake", cube, "-o", path("missing/dir/out.vdb"), "--resolution", "8"}), 73, "out.vdb", {"does not exist"});
  expectError(run({"bind", cube, model, "-o", path("missing/w.cbw"), "--method", "mvc"}), 73, "w.cbw", {"does not exist"});
  // Root ignores directory permissions: use a directory no one can write to.
  std::string readOnly = "/proc";
  if (geteuid() != 0) {
    readOnly = path("ro");
    ASSERT_EQ(mkdir(readOnly.c_str(), 0555), 0);
  }
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"bake", cube, "-o", readOnly + "/out.vdb", "--resolution", "8"},
           {"bind", cube, model, "-o", readOnly + "/w.cbw", "--method", "mvc"}}) {
    const RunResult r = run(args);
    EXPECT_EQ(r.exitCode, 73) << r.describe();
    EXPECT_EQ(splitLines(r.err).size(), 1u) << r.err;
    EXPECT_NE(r.err.find(readOnly + "/"), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace cagebake_cli_test
