// The state file of `scvbench up`: kept in the user's private directory, refused when it is not
// the user's, and believed only while its pid is the supervisor that wrote it (executable and
// start time), so that a forged or stale file never gets another process signalled.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "scv/supervisor/live_bench.hpp"

namespace fs = std::filesystem;
namespace sup = scv::supervisor;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("scv_live_state_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

mode_t modeOf(const fs::path& p) {
  struct stat st {};
  ::lstat(p.c_str(), &st);
  return st.st_mode & 0777;
}

void writeState(const fs::path& p, pid_t pid, const std::string& exe, long long start_time) {
  std::ofstream(p) << "{\"pid\": " << pid << ", \"domain\": 5, \"run_dir\": \"x\", \"scenario\": \"s\", \"qos\": \"\""
                   << ", \"exe\": \"" << exe << "\", \"start_time\": " << start_time << "}\n";
}

std::string readError() {
  try {
    sup::readLiveState();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// Environment for one test: the state file at `file` ($SCVBENCH_UP_STATE) or, with file empty,
// at the default location under `xdg` ($XDG_RUNTIME_DIR).
struct StateEnv {
  StateEnv(const fs::path& file, const fs::path& xdg = {}) {
    if (!file.empty())
      ::setenv("SCVBENCH_UP_STATE", file.c_str(), 1);
    else
      ::unsetenv("SCVBENCH_UP_STATE");
    if (!xdg.empty()) ::setenv("XDG_RUNTIME_DIR", xdg.c_str(), 1);
  }
  ~StateEnv() {
    ::unsetenv("SCVBENCH_UP_STATE");
    ::unsetenv("XDG_RUNTIME_DIR");
  }
};

}  // namespace

TEST(LiveState, PrivateDirIsCreatedTightenedOrRefused) {
  const fs::path d = scratch("private");
  sup::ensurePrivateDir((d / "new").string());
  EXPECT_EQ(modeOf(d / "new"), 0700u);
  fs::create_directory(d / "open");
  ::chmod((d / "open").c_str(), 0755);
  sup::ensurePrivateDir((d / "open").string());
  EXPECT_EQ(modeOf(d / "open"), 0700u);
  fs::create_directory_symlink(d / "open", d / "link");
  EXPECT_THROW(sup::ensurePrivateDir((d / "link").string()), std::runtime_error);
  if (::getuid() == 0) {  // another user's directory (only root can make one here)
    fs::create_directory(d / "theirs");
    ASSERT_EQ(::chown((d / "theirs").c_str(), 65534, 65534), 0);
    EXPECT_THROW(sup::ensurePrivateDir((d / "theirs").string()), std::runtime_error);
  }
}

TEST(LiveState, TheWritersOwnFileIsBelieved) {
  const fs::path d = scratch("own");
  StateEnv env({}, d);
  sup::LiveBenchState s;
  s.pid = ::getpid();
  s.domain = 7;
  s.run_dir = "r";
  sup::writeLiveState(s);
  EXPECT_EQ(sup::liveStatePath(), (d / "scvbench-up" / "current.json").string());
  EXPECT_EQ(modeOf(d / "scvbench-up"), 0700u);
  EXPECT_EQ(modeOf(d / "scvbench-up" / "current.json"), 0600u);
  const sup::LiveBenchState back = sup::readLiveState();
  EXPECT_EQ(back.pid, ::getpid());
  EXPECT_EQ(back.exe, sup::processExe(::getpid()));
  EXPECT_EQ(back.start_time, sup::processStartTime(::getpid()));
  EXPECT_GT(back.start_time, 0);
}

TEST(LiveState, AForgedFileNamingPidOneIsRefused) {
  const fs::path d = scratch("pid1");
  StateEnv env(d / "current.json");
  // even with this test's own executable named: pid 1 does not have its start time
  writeState(d / "current.json", 1, sup::processExe(::getpid()), sup::processStartTime(::getpid()));
  EXPECT_NE(readError().find("process 1 is not the bench's supervisor"), std::string::npos) << readError();
  writeState(d / "current.json", 1, "", 0);  // and with nothing recorded at all
  EXPECT_NE(readError().find("is not the bench's supervisor"), std::string::npos) << readError();
}

TEST(LiveState, ALiveProcessThatIsNotASupervisorIsRefused) {
  const fs::path d = scratch("other");
  StateEnv env(d / "current.json");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::execlp("sleep", "sleep", "30", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // wait until the child runs sleep (its exe changes at exec)
  for (int i = 0; i < 200 && sup::processExe(child) == sup::processExe(::getpid()); ++i) ::usleep(5000);
  // its real start time, but the executable this bench's supervisor would have
  writeState(d / "current.json", child, sup::processExe(::getpid()), sup::processStartTime(child));
  EXPECT_NE(readError().find("is not the bench's supervisor"), std::string::npos) << readError();
  // its real executable, but another start time (the pid reused after the bench ended)
  writeState(d / "current.json", child, sup::processExe(child), sup::processStartTime(child) + 1);
  EXPECT_NE(readError().find("is not the bench's supervisor"), std::string::npos) << readError();
  EXPECT_EQ(::kill(child, 0), 0);  // nothing signalled it
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
}

TEST(LiveState, AFileOrDirectoryNotTheUsersIsRefused) {
  const fs::path d = scratch("owner");
  {
    // the default directory open to others: refused even with a genuine file in it
    StateEnv env({}, d);
    sup::LiveBenchState s;
    s.pid = ::getpid();
    sup::writeLiveState(s);
    ::chmod((d / "scvbench-up").c_str(), 0755);
    EXPECT_NE(readError().find("is not yours alone"), std::string::npos) << readError();
  }
  if (::getuid() == 0) {
    StateEnv env(d / "scvbench-up" / "current.json");
    ASSERT_EQ(::chown((d / "scvbench-up" / "current.json").c_str(), 65534, 65534), 0);
    EXPECT_NE(readError().find("owned by uid 65534, not by you"), std::string::npos) << readError();
  }
}
