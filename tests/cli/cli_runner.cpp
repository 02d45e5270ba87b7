#include "cli_runner.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

extern char** environ;

namespace cagebake_cli_test {
namespace fs = std::filesystem;

namespace {

std::string tempRoot() {
  const char* t = std::getenv("TMPDIR");
  return (t && *t) ? t : "/tmp";
}

// A temporary capture file outside any test directory; returns its fd and path.
int makeCaptureFile(std::string& path) {
  std::string pattern = tempRoot() + "/cagebake-cli-capture-XXXXXX";
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  const int fd = mkstemp(buffer.data());
  path = buffer.data();
  return fd;
}

std::string slurpAndRemove(int fd, const std::string& path) {
  std::string text;
  lseek(fd, 0, SEEK_SET);
  char chunk[65536];
  for (;;) {
    const ssize_t n = read(fd, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    text.append(chunk, static_cast<std::size_t>(n));
  }
  close(fd);
  unlink(path.c_str());
  return text;
}

}  // namespace

const char* cagebakeBinary() { return CAGEBAKE_BIN; }
const char* sharedDataDir() { return CAGEBAKE_SHARED_DATA; }

std::string RunResult::describe() const {
  std::ostringstream s;
  s << "exit code " << exitCode << (signaled ? " (killed by a signal)" : "") << "\n--- stdout ---\n"
    << out << "--- stderr ---\n"
    << err << "--------------";
  return s.str();
}

RunResult runCagebake(const std::vector<std::string>& args, const std::vector<std::string>& env, ChildLimit limit) {
  RunResult result;
  std::string outPath, errPath;
  const int outFd = makeCaptureFile(outPath);
  const int errFd = makeCaptureFile(errPath);
  if (outFd < 0 || errFd < 0) {
    ADD_FAILURE() << "cannot create capture files in " << tempRoot() << ": " << std::strerror(errno);
    return result;
  }

  // Everything the child needs is prepared before fork().
  std::vector<std::string> argStorage;
  argStorage.push_back(cagebakeBinary());
  argStorage.insert(argStorage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argStorage) argv.push_back(a.data());
  argv.push_back(nullptr);

  std::vector<std::string> envStorage;
  for (char** e = environ; e && *e; ++e) {
    const std::string entry = *e;
    const std::string name = entry.substr(0, entry.find('='));
    const bool overridden = std::any_of(env.begin(), env.end(), [&](const std::string& x) {
      return x.substr(0, x.find('=')) == name;
    });
    // The fault-injection hook must only be active when a test asks for it.
    if (!overridden && name != "CAGEBAKE_INJECT_FAULT") envStorage.push_back(entry);
  }
  envStorage.insert(envStorage.end(), env.begin(), env.end());
  std::vector<char*> envp;
  for (std::string& e : envStorage) envp.push_back(e.data());
  envp.push_back(nullptr);

  const pid_t pid = fork();
  if (pid < 0) {
    ADD_FAILURE() << "fork failed: " << std::strerror(errno);
    return result;
  }
  if (pid == 0) {
    const int devNull = open("/dev/null", O_RDONLY);
    if (devNull >= 0) dup2(devNull, STDIN_FILENO);
    dup2(outFd, STDOUT_FILENO);
    dup2(errFd, STDERR_FILENO);
    if (limit.resource >= 0) {
      signal(SIGXFSZ, SIG_DFL);  // as from a shell: cagebake itself must cope with the limit
      const rlimit r{limit.value, limit.value};
      setrlimit(limit.resource, &r);
    }
    execve(argv[0], argv.data(), envp.data());
    const char msg[] = "cli_runner: execve failed\n";
    (void)!write(STDERR_FILENO, msg, sizeof msg - 1);
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) {
    result.exitCode = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    result.signaled = true;
    result.exitCode = 128 + WTERMSIG(status);
  }
  result.out = slurpAndRemove(outFd, outPath);
  result.err = slurpAndRemove(errFd, errPath);
  return result;
}

TempDir::TempDir() {
  std::string pattern = tempRoot() + "/cagebake-cli-test-XXXXXX";
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  if (!mkdtemp(buffer.data())) {
    ADD_FAILURE() << "mkdtemp failed: " << std::strerror(errno);
    return;
  }
  path_ = buffer.data();
}

TempDir::~TempDir() {
  if (path_.empty()) return;
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::set<std::string> TempDir::entries() const {
  std::set<std::string> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(path_, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    out.insert(fs::relative(it->path(), path_).string());
  return out;
}

bool fileExists(const std::string& path) {
  struct stat st {};
  return lstat(path.c_str(), &st) == 0;
}

void writeFile(const std::string& path, const std::string& contents) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
  out.close();
  if (!out) ADD_FAILURE() << "cannot write test input " << path;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::string line;
  std::istringstream in(text);
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

bool startsWith(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

bool containsNoCase(const std::string& haystack, const std::string& needle) {
  auto lower = [](std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
  };
  return lower(haystack).find(lower(needle)) != std::string::npos;
}

std::vector<Point> parseXyz(const std::string& text) {
  std::vector<Point> points;
  for (std::string line : splitLines(text)) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream fields(line);
    Point p;
    if (fields >> p[0] >> p[1] >> p[2]) points.push_back(p);
  }
  return points;
}

std::pair<int, std::string> shellOutput(const std::string& command) {
  std::FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return {-1, ""};
  std::string text;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) text.append(buf, n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text};
}

std::vector<Point> parseObjVertices(const std::string& text) {
  std::vector<Point> points;
  for (const std::string& line : splitLines(text)) {
    if (!startsWith(line, "v ") && !startsWith(line, "v\t")) continue;
    std::istringstream fields(line.substr(2));
    Point p;
    if (fields >> p[0] >> p[1] >> p[2]) points.push_back(p);
  }
  return points;
}

}  // namespace cagebake_cli_test
