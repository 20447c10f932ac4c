#include <gtest/gtest.h>
#include <unistd.h>

#include <time.h>

#include <cstdlib>
#include <fstream>

#include "scv/can/candump_log.hpp"

using namespace scv::can;

TEST(CandumpLog, FormatsLikeCandump) {
  LogEntry e;
  e.sec = 1700000000;
  e.usec = 42;
  e.iface = "vcan0";
  e.frame.id = 0x110;
  e.frame.dlc = 3;
  e.frame.data = {0x01, 0xAB, 0xFF};
  EXPECT_EQ(formatLogLine(e), "(1700000000.000042) vcan0 110#01ABFF");
  e.frame.extended = true;
  e.frame.id = 0x1ABCDE0;
  e.frame.dlc = 0;
  EXPECT_EQ(formatLogLine(e), "(1700000000.000042) vcan0 01ABCDE0#");
  CanFrame r;
  r.id = 0x7FF;
  r.rtr = true;
  EXPECT_EQ(formatFrame(r), "7FF#R");
}

TEST(CandumpLog, ParsesWhatItFormatsExactly) {
  for (const std::string line : {"(1700000000.123456) vcan0 110#E803C0FE000003A2", "(0.000001) can1 1FFFFFFF#00",
                                 "(12.500000) vcan0 210#", "(3.000000) vcan0 123#R"}) {
    EXPECT_EQ(formatLogLine(parseLogLine(line, "x")), line);
  }
  const LogEntry e = parseLogLine("(1700000000.123456) vcan0 110#e8.03", "x");  // cansend-style dots
  EXPECT_EQ(e.sec, 1700000000);
  EXPECT_EQ(e.usec, 123456);
  EXPECT_EQ(e.timeUs(), 1700000000123456LL);
  EXPECT_EQ(e.frame.dlc, 2);
  EXPECT_EQ(e.frame.data[0], 0xE8);
  // candump -L may append direction flags (" R"/" T"): ignored.
  EXPECT_EQ(parseLogLine("(1.000000) vcan0 110#01 R", "x").frame.dlc, 1);
}

TEST(CandumpLog, MalformedLinesNameFileAndLine) {
  const std::string path = ::testing::TempDir() + "/bad-" + std::to_string(getpid()) + ".log";
  {
    std::ofstream f(path);
    f << "(1.000000) vcan0 110#00\n\n(2.000000) vcan0 110#0\n";
  }
  try {
    readCanLog(path);
    FAIL();
  } catch (const CanConfigError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":3: frame data '0' has an odd number of hex digits");
  }
  for (const std::string bad :
       {"1.000000 vcan0 110#00", "(1.0) vcan0 110#00", "(1.000000) vcan0 110", "(1.000000) vcan0 800#00",
        "(1.000000) vcan0 110#000102030405060708", "(1.000000) vcan0 110##1122", "(1.000000) vcan0 11#00",
        "(1.000000) vcan0 1G0#00", "(1.000000) vcan0", "(100000000000000000000.000000) vcan0 110#00"}) {
    EXPECT_THROW(parseLogLine(bad, "x"), CanConfigError) << bad;
  }
  try {
    parseLogLine("(100000000000000000000.000000) vcan0 110#00", "x:4");
    FAIL();
  } catch (const CanConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "x:4: timestamp '100000000000000000000.000000' out of range (seconds 0..10^12)");
  }
  unlink(path.c_str());
}

TEST(CandumpLog, WriterAppendsParseableLinesWithWallClockStamps) {
  const std::string path = ::testing::TempDir() + "/w-" + std::to_string(getpid()) + ".log";
  unlink(path.c_str());
  // CLOCK_REALTIME as the writer uses (time() reads a coarser clock that may lag by a tick).
  auto realtimeSec = [] {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<int64_t>(ts.tv_sec);
  };
  const int64_t before = realtimeSec();
  {
    CanLogWriter w(path);
    CanFrame f;
    f.id = 0x210;
    f.dlc = 8;
    f.data = {1, 2, 3, 4, 5, 6, 7, 8};
    w.write("vcan0", f);
    f.data[0] = 9;
    w.write("vcan0", f);
  }
  const auto log = readCanLog(path);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(formatFrame(log[0].frame), "210#0102030405060708");
  EXPECT_EQ(formatFrame(log[1].frame), "210#0902030405060708");
  EXPECT_GE(log[0].sec, before);
  EXPECT_LE(log[0].sec, realtimeSec());
  EXPECT_LE(log[0].timeUs(), log[1].timeUs());
  unlink(path.c_str());
  EXPECT_THROW(CanLogWriter("/nonexistent-dir/x.log"), std::runtime_error);
}

// python-can (Debian python3-can, installed by deploy/install-deps.sh) reads the log the bench
// writes: same timestamps, channels, ids, flags, lengths and data. A missing python3-can fails.
TEST(CandumpLog, PythonCanReadsTheBenchLog) {
  const std::string path = ::testing::TempDir() + "/py-" + std::to_string(getpid()) + ".log";
  const std::string out = path + ".out";
  unlink(path.c_str());
  std::vector<LogEntry> entries;
  const char* lines[] = {"(1700000000.000042) vcan0 110#E803C0FE000003A2", "(1700000000.008042) vcan0 210#0102",
                         "(1700000001.500000) can1 1ABCDE01#DEADBEEF", "(1700000002.000001) vcan0 710#"};
  {
    CanLogWriter w(path);
    for (const char* l : lines) {
      entries.push_back(parseLogLine(l, "t"));
      w.write(entries.back());
    }
  }
  const std::string cmd = std::string("/usr/bin/python3 ") + SCV_SOURCE_DIR + "/tests/can/python_can_reads_log.py " +
                          path + " > " + out + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "python-can could not read the log (is python3-can installed?)";
  std::ifstream in(out);
  std::string line;
  size_t i = 0;
  for (; std::getline(in, line); ++i) {
    ASSERT_LT(i, entries.size()) << line;
    const LogEntry& e = entries[i];
    char want[200];
    std::string data;
    for (int b = 0; b < e.frame.dlc; ++b) {
      char h[3];
      std::snprintf(h, sizeof h, "%02X", e.frame.data[b]);
      data += h;
    }
    std::snprintf(want, sizeof want, "%lld.%06lld %s %X %d %d %d %s", (long long)e.sec, (long long)e.usec,
                  e.iface.c_str(), e.frame.id, int(e.frame.extended), int(e.frame.rtr), int(e.frame.dlc), data.c_str());
    // python prints the dlc-0 frame with an empty data field: strip a trailing space on both sides.
    std::string w = want;
    while (!w.empty() && w.back() == ' ') w.pop_back();
    while (!line.empty() && line.back() == ' ') line.pop_back();
    EXPECT_EQ(line, w);
  }
  EXPECT_EQ(i, entries.size());
  unlink(path.c_str());
  unlink(out.c_str());
}

// A stream without newlines (/dev/zero) is refused at the line cap, naming the line.
TEST(CandumpLog, EndlessLineIsRefusedAtTheLineCap) {
  try {
    (void)readCanLog("/dev/zero");
    FAIL() << "accepted /dev/zero";
  } catch (const CanConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/zero:1: line longer than 4096 bytes"), std::string::npos) << e.what();
  }
}
