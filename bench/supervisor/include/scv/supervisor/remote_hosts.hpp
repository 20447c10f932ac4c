#pragma once
// The supervisor's side of a placed run on hosts reached over ssh (docs/deploy.md): per remote
// host a staging directory that receives the resolved scenario and the QoS file before the
// services start, the ssh launcher of each service (`scvbench remote-exec` at the far end,
// scv/dds/remote_exec.hpp), and at the end the files the services wrote there fetched back into
// the run directory, the staging directory removed.
#include <chrono>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "scv/supervisor/placement.hpp"

namespace scv::supervisor {

// POSIX-shell single quoting: ssh hands the remote shell one command line.
std::string shellQuote(const std::string& s);

struct CommandResult {
  int code = -1;       // exit status; -1: not run or timed out (killed)
  std::string output;  // stdout and stderr, at most 64 KiB
};
// Runs argv (argv[0] looked up in PATH) with stdin from `stdin_path` (empty: /dev/null), killed
// after `timeout`.
CommandResult runCommand(const std::vector<std::string>& argv, const std::string& stdin_path,
                         std::chrono::milliseconds timeout);

class RemoteHosts {
 public:
  // The run's staging directory on each host: WORK_DIR/<run directory name>-d<domain>-<host>.
  RemoteHosts(const Placement& p, const std::filesystem::path& run_dir, int domain);

  const std::string& stagingDir(const PlacedHost& h) const { return staging_.at(h.name); }
  // The staging directory's subdirectory with a host's part of the DDS Security keystore.
  static constexpr const char* kSecurityDir = "security";
  // Copies `files` (local paths) into every remote host's staging directory, and with a keystore
  // (not empty) into its kSecurityDir the files of the identities of the services placed there
  // (keystoreFilesFor: the CA's certificate, the governance, their own keys, certificates and
  // permissions; never the CA's key); throws std::runtime_error naming the host and ssh's message.
  void stage(const std::vector<std::filesystem::path>& files, const std::string& keystore = "") const;
  // The services placed on remote host `host`.
  std::vector<std::string> servicesOn(const std::string& host) const;
  // ssh ... HOST -- BIN/scvbench remote-exec --chdir DIR -- : the argv that precedes a service's
  // own command line (quoted for the remote shell by quotedArgs).
  // realtime_priority > 0: remote-exec puts itself and the service at SCHED_FIFO that priority
  std::vector<std::string> launcher(const PlacedHost& h, int realtime_priority = 0) const;
  static std::vector<std::string> quotedArgs(const std::vector<std::string>& argv);
  // Fetches every file of each staging directory but `skip` into `run_dir` (an existing file of the
  // same name is kept: the supervisor's own copy), then removes the staging directories. Returns
  // one message per host that failed (the run's outcome is not changed by a failed fetch: its
  // recordings are the supervisor's; the message goes to the run's log).
  std::vector<std::string> collect(const std::vector<std::string>& skip) const;

  // ssh argv to `h` running `command` (one remote shell line).
  std::vector<std::string> ssh(const PlacedHost& h, const std::string& command) const;

 private:
  const Placement& p_;
  std::filesystem::path run_dir_;
  std::map<std::string, std::string> staging_;
};

}  // namespace scv::supervisor
