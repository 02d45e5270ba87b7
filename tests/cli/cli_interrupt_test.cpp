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
    const pid_t pid = startPausedBeforeCommit({"bake", cage, "-o", path("cube.vdb"), "--resolution", "16", "--quiet"},
                                              ".cube.vdb.tmp-");
    ASSERT_GT(pid, 0);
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
