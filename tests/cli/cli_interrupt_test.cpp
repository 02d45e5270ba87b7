// An interrupt during a bake's write leaves neither the output nor its temporary file.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "cli_fixtures.h"

namespace cagebake_cli_test {
namespace {

class CliInterrupt : public CliTest {};

TEST_F(CliInterrupt, SignalDuringTheWriteLeavesNoFile) {
  const std::string cage = cubeCage();
  for (int sig : {SIGINT, SIGTERM}) {
    const std::string out = path("cube.vdb");
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      setenv("CAGEBAKE_TEST_PAUSE_BEFORE_COMMIT", "30", 1);
      const int null = open("/dev/null", 1);
      dup2(null, 1);
      dup2(null, 2);
      execl(cagebakeBinary(), cagebakeBinary(), "bake", cage.c_str(), "-o", out.c_str(), "--resolution", "16", "--quiet",
            static_cast<char*>(nullptr));
      _exit(127);
    }
    // Wait until the complete temporary file is waiting for its rename.
    bool pending = false;
    for (int i = 0; i < 600 && !pending; ++i) {
      for (const std::string& e : dir_.entries())
        if (e.find(".cube.vdb.tmp-") == 0) pending = true;
      if (!pending) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_TRUE(pending) << "the bake never reached its write";
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    kill(pid, sig);
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << "status " << status;
    EXPECT_EQ(dir_.entries(), std::set<std::string>{"cube.obj"}) << "signal " << sig;
  }
}

}  // namespace
}  // namespace cagebake_cli_test
