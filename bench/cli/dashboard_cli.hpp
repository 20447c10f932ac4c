#pragma once
// What `scvbench dashboard` and `scvbench up --dashboard` share: the --listen option, the token
// for an address off loopback, and the server run beside the command's own work.
#include <functional>
#include <iostream>
#include <string>
#include <thread>

#include "command.hpp"
#include "scv/dashboard/dashboard.hpp"

namespace scv::cli {

// `option` ADDR:PORT (--listen, up's --dashboard); an address off loopback gets a fresh random token.
inline bool parseDashboardListen(const char* command, const char* option, const std::string& text,
                                 scv::dashboard::DashboardOptions& opt) {
  try {
    opt.listen = scv::dashboard::parseListen(text);
  } catch (const std::invalid_argument& e) {
    std::cerr << "scvbench " << command << ": " << option << ": " << e.what() << "\n";
    return false;
  }
  opt.token = scv::dashboard::isLoopback(opt.listen.host) ? "" : scv::dashboard::randomToken();
  return true;
}

// Binds (exit 1 if it cannot), runs `prepare` (exit 1 if it throws), prints the URL on stdout (so
// that a script reading it finds a server that is ready), serves on a thread while `work` runs
// with the server, then stops it. Returns work's exit code.
inline int serveDashboard(const char* command, const scv::dashboard::DashboardOptions& opt,
                          const std::function<void(scv::dashboard::Dashboard&)>& prepare,
                          const std::function<int(scv::dashboard::Dashboard&)>& work) {
  scv::dashboard::Dashboard d(opt);
  int port = -1;
  try {
    port = d.bind();
    if (prepare) prepare(d);
  } catch (const std::exception& e) {
    std::cerr << "scvbench " << command << ": dashboard: " << e.what() << "\n";
    return kExitFailed;
  }
  std::cout << "dashboard: http://" << opt.listen.host << ":" << port << "/"
            << (opt.token.empty() ? "" : "?token=" + opt.token) << std::endl;
  std::thread server([&] { d.serve(); });
  int code = kExitFailed;
  try {
    code = work(d);
  } catch (const std::exception& e) {
    std::cerr << "scvbench " << command << ": dashboard: " << e.what() << "\n";
  }
  d.stop();
  server.join();
  return code;
}

}  // namespace scv::cli
