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
        "(1.000000) vcan0 110#000102030405060708", "(1.000000) vcan0 110##1122x", "(1.000000) vcan0 11#00",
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

// Every frame form canplayer (can-utils' parse_canframe) accepts: error frames, CAN FD with its
// flags digit, the raw DLC suffix of classic frames, RTR with length and raw DLC; each formats back
// to the same text, as candump writes it.
TEST(CandumpLog, EveryCanplayerFrameFormParsesAndFormatsBack) {
  // error frame: CAN_ERR_FLAG in an 8-digit id, the class bits in the id, details in the data
  CanFrame e = parseFrame("20000080#0000000000000000", "x");
  EXPECT_TRUE(e.error);
  EXPECT_FALSE(e.extended);
  EXPECT_EQ(e.id, 0x80u);  // CAN_ERR_BUSERROR
  EXPECT_EQ(e.dlc, 8);
  e = parseFrame("20000044#0010000000000000", "x");  // bus-off + controller (rx passive)
  EXPECT_EQ(e.id, 0x44u);
  EXPECT_EQ(e.data[1], 0x10);
  // 8 digits without the flag: extended
  EXPECT_TRUE(parseFrame("00000110#00", "x").extended);
  EXPECT_FALSE(parseFrame("00000110#00", "x").error);
  // CAN FD: ##<flags><data>, up to 64 bytes
  CanFrame fd = parseFrame("110##1E803C0FE000003A2", "x");
  EXPECT_TRUE(fd.fd);
  EXPECT_EQ(fd.fd_flags, CanFrame::kFdBrs);
  EXPECT_EQ(fd.dlc, 8);
  EXPECT_EQ(fd.data[7], 0xA2);
  std::string sixty_four = "1ABCDE01##3";
  for (int i = 0; i < 64; ++i) sixty_four += "A5";
  fd = parseFrame(sixty_four, "x");
  EXPECT_TRUE(fd.fd && fd.extended);
  EXPECT_EQ(fd.dlc, 64);
  EXPECT_EQ(fd.fd_flags, 3);
  EXPECT_EQ(fd.data[63], 0xA5);
  EXPECT_EQ(parseFrame("210##0", "x").dlc, 0);
  // raw DLC of a classic 8-byte frame
  CanFrame raw = parseFrame("123#1122334455667788_E", "x");
  EXPECT_EQ(raw.dlc, 8);
  EXPECT_EQ(raw.len8_dlc, 14);
  CanFrame rtr = parseFrame("123#R8_F", "x");
  EXPECT_TRUE(rtr.rtr);
  EXPECT_EQ(rtr.dlc, 8);
  EXPECT_EQ(rtr.len8_dlc, 15);
  EXPECT_EQ(parseFrame("123#R3", "x").dlc, 3);
  for (const std::string f :
       {"20000080#0000000000000000", "20000004#0004000000000000", "110##1E803C0FE000003A2", sixty_four.c_str(),
        "210##0", "210##2", "123#1122334455667788_E", "123#R8_F", "123#R3", "123#R"}) {
    EXPECT_EQ(formatFrame(parseFrame(f, "x")), f);
    const std::string line = "(1700000000.000001) vcan0 " + f;
    EXPECT_EQ(formatLogLine(parseLogLine(line, "x")), line);
  }
  // dots between bytes are read in FD frames as well
  EXPECT_EQ(formatFrame(parseFrame("110##0E8.03", "x")), "110##0E803");
}

TEST(CandumpLog, BadFrameFormsAreRefusedNamingWhy) {
  auto why = [](const std::string& f) {
    try {
      parseFrame(f, "f.log:7");
    } catch (const CanConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  std::string too_long = "110##0";
  for (int i = 0; i < 65; ++i) too_long += "00";
  EXPECT_EQ(why(too_long).substr(0, 21), "f.log:7: frame data '");
  EXPECT_NE(why(too_long).find("longer than 64 bytes"), std::string::npos);
  EXPECT_EQ(why("110##"), "f.log:7: CAN FD frame '110##' needs a flags digit after '##'");
  EXPECT_EQ(why("110##G00"), "f.log:7: CAN FD frame '110##G00' needs a flags digit after '##'");
  EXPECT_EQ(why("110#0011_9"), "f.log:7: frame '110#0011_9': a raw DLC suffix needs 8 data bytes");
  EXPECT_EQ(why("110#1122334455667788_8"), "f.log:7: frame '110#1122334455667788_8': raw DLC '8' must be 9..F");
  EXPECT_EQ(why("110#1122334455667788_"), "f.log:7: frame '110#1122334455667788_': bad DLC suffix '_'");
  EXPECT_EQ(why("110#R3_9"), "f.log:7: bad RTR frame '110#R3_9' (a raw DLC needs length 8)");
  EXPECT_EQ(why("110#R9"), "f.log:7: bad RTR frame '110#R9'");
  EXPECT_EQ(why("20000080#R"), "f.log:7: error frame '20000080#R' cannot be an RTR");
  EXPECT_EQ(why("20000080##100"), "f.log:7: error frame '20000080##100' cannot be CAN FD");
  EXPECT_EQ(why("60000080#00"), "f.log:7: error frame id '60000080' has bits beyond CAN_ERR_MASK");
  EXPECT_NE(why("110#000102030405060708").find("(CAN FD frames are written '##<flags><data>')"), std::string::npos);
}

// candump -l writes "DROPCOUNT: ..." lines when its socket lost frames; canplayer skips them (and
// any line not starting with '('). They are skipped and summed; '#' comments are skipped; other
// text is still an error naming file and line (a wrong file is reported, not played as empty).
TEST(CandumpLog, DropCountAndCommentLinesAreSkippedOtherTextIsAnError) {
  const std::string path = ::testing::TempDir() + "/drop-" + std::to_string(getpid()) + ".log";
  {
    std::ofstream f(path);
    f << "# recorded on the rig\n(1.000000) vcan0 110#00\n"
         "DROPCOUNT: dropped 3 CAN frames on 'vcan0' socket (total drops 3)\n"
         "(1.000100) vcan0 20000080#0000000000000000\n(1.000200) vcan0 110##1AA\n"
         "DROPCOUNT: dropped 1 CAN frame on 'vcan0' socket (total drops 4)\n";
  }
  CanLogInfo info;
  const auto log = readCanLog(path, &info);
  ASSERT_EQ(log.size(), 3u);
  EXPECT_TRUE(log[1].frame.error);
  EXPECT_TRUE(log[2].frame.fd);
  EXPECT_EQ(info.dropcount_lines, 2u);
  EXPECT_EQ(info.dropped_frames, 4u);
  EXPECT_EQ(info.comment_lines, 1u);
  {
    std::ofstream f(path);
    f << "(1.000000) vcan0 110#00\nDROPCOUNT: dropped 3 CAN frames\nsomething else\n";
  }
  try {
    readCanLog(path);
    FAIL();
  } catch (const CanConfigError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":3: expected '(seconds.microseconds)' at the start of the line");
  }
  unlink(path.c_str());
}

TEST(CandumpLog, WriterUsesTheGivenReceiveStampAndWritesDropCountLines) {
  const std::string path = ::testing::TempDir() + "/stamp-" + std::to_string(getpid()) + ".log";
  unlink(path.c_str());
  {
    CanLogWriter w(path);
    CanFrame f;
    f.id = 0x210;
    f.dlc = 1;
    w.write("vcan0", f, 1700000000, 123456789);  // ns truncated to us, as candump's timeval
    w.writeDropCount("vcan0", 5, 7);
    w.writeDropCount("vcan0", 1, 8);
    w.writeDropCount("vcan0", 0, 8);  // nothing lost: no line
  }
  std::ifstream in(path);
  std::string l1, l2, l3, l4;
  std::getline(in, l1);
  std::getline(in, l2);
  std::getline(in, l3);
  EXPECT_EQ(l1, "(1700000000.123456) vcan0 210#00");
  EXPECT_EQ(l2, "DROPCOUNT: dropped 5 CAN frames on 'vcan0' socket (total drops 7)");
  EXPECT_EQ(l3, "DROPCOUNT: dropped 1 CAN frame on 'vcan0' socket (total drops 8)");
  EXPECT_FALSE(std::getline(in, l4));
  unlink(path.c_str());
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
