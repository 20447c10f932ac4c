// scvbench replay LOG --iface IFACE [--speed X] [--map OUT=LOGGED]... [--ids ID,...]
// Plays a candump log onto a CAN bus with its recorded timing, as canplayer does.
#include <iostream>

#include "command.hpp"
#include "scv/can/replay.hpp"

namespace {

const char* kReplayUsage =
    "usage: scvbench replay LOG --iface IFACE [--speed X] [--map OUT=LOGGED]... [--ids ID[,ID...]]\n"
    "  LOG          candump log: lines '(seconds.microseconds) iface ID#DATA' (candump -l, DIR/can.log)\n"
    "  --iface      output interface for frames whose logged interface is not mapped\n"
    "  --speed X    time scale, > 0 (2: twice as fast); default 1\n"
    "  --map OUT=LOGGED  frames logged on interface LOGGED are sent on OUT (canplayer's\n"
    "               <write-if>=<log-if>; repeatable); LOGGED must occur in the log (else exit 2)\n"
    "  --ids        replay only these hex ids, as candump writes them: up to 3 digits an 11-bit id\n"
    "               (210: the servo's feedback), 8 digits a 29-bit one (00000210)\n"
    "exit: 0 all frames sent, 1 a frame could not be sent or the interface failed, 2 bad input\n";

int runReplay(const std::vector<std::string>& args) {
  for (const auto& a : args)
    if (a == "--help" || a == "-h") {
      std::cout << kReplayUsage;
      return scv::cli::kExitOk;
    }
  scv::can::ReplayCommandLine cl;
  std::vector<scv::can::LogEntry> log;
  try {
    cl = scv::can::parseReplayArgs(args);
    log = scv::can::readCanLog(cl.log_path);
    scv::can::checkReplayMap(cl.options, log, cl.log_path);
  } catch (const scv::can::CanConfigError& e) {
    std::cerr << e.what() << "\n" << kReplayUsage;
    return scv::cli::kExitBadInput;
  }
  scv::can::Replayer player(
      cl.options, [] { return scv::can::makeSocketCanSocket(); }, scv::can::systemClock());
  scv::can::ReplayStats st;
  try {
    st = player.play(log);
  } catch (const std::exception& e) {
    std::cerr << "scvbench replay: " << e.what() << "\n";
    return scv::cli::kExitFailed;
  }
  std::cout << "replayed " << st.sent << " of " << log.size() << " frames (skipped " << st.skipped << ", dropped "
            << st.dropped << ", failed " << st.failed << ", retries " << st.retries << ", late>1ms " << st.late
            << ", max lateness " << st.max_lateness_s * 1e3 << " ms)\n";
  return (st.dropped == 0 && st.failed == 0) ? scv::cli::kExitOk : scv::cli::kExitFailed;
}

}  // namespace

SCV_REGISTER_COMMAND("replay", "plays a candump log onto a CAN interface with its recorded timing", &runReplay);
