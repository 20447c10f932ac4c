// scv::common::LineFile and writeWholeFile: whole lines, the flush interval, a checked write error
// (/dev/full answers every write with ENOSPC; the full tmpfs of a real run is in
// tests/dds/test_recording_integration.cpp).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "scv/common/line_file.hpp"

namespace fs = std::filesystem;
using scv::common::LineFile;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

fs::path tempFile(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / "line-file";
  fs::create_directories(d);
  return d / name;
}

}  // namespace

TEST(LineFile, BuffersWholeLinesUntilTheirIntervalHasPassed) {
  const fs::path p = tempFile("interval.csv");
  LineFile f(p.string(), std::chrono::milliseconds(100));
  EXPECT_TRUE(f.writeLine("a,b"));
  EXPECT_TRUE(f.flushIfDue());
  EXPECT_EQ(slurp(p), "") << "flushed before its interval";
  std::this_thread::sleep_for(std::chrono::milliseconds(120));
  // no other line follows: the timer's flushIfDue() writes it (bench_event.csv's case)
  EXPECT_TRUE(f.flushIfDue());
  EXPECT_EQ(slurp(p), "a,b\n");
  EXPECT_TRUE(f.writeLine("1,2"));
  EXPECT_EQ(f.lines(), 2u);
  EXPECT_TRUE(f.close());
  EXPECT_EQ(slurp(p), "a,b\n1,2\n");
  EXPECT_FALSE(f.writeLine("after close"));
}

// A fast writer does not wait for the interval once kMaxBuffered bytes are buffered.
TEST(LineFile, AFullBufferIsWrittenBeforeItsInterval) {
  const fs::path p = tempFile("fast.csv");
  LineFile f(p.string(), std::chrono::hours(1));
  const std::string line(99, 'x');
  size_t lines = 0;
  while (lines * 100 < LineFile::kMaxBuffered) {
    ASSERT_TRUE(f.writeLine(line));
    ++lines;
  }
  EXPECT_EQ(fs::file_size(p), lines * 100);
}

TEST(LineFile, WriteErrorIsKeptNamingTheFileAndLaterLinesAreDropped) {
  LineFile f("/dev/full", std::chrono::hours(1));
  EXPECT_TRUE(f.writeLine("buffered"));
  EXPECT_FALSE(f.failed());
  EXPECT_FALSE(f.flush());
  EXPECT_TRUE(f.failed());
  EXPECT_EQ(f.error(), "/dev/full: No space left on device");
  EXPECT_FALSE(f.writeLine("dropped"));
  EXPECT_EQ(f.lines(), 0u);
  EXPECT_FALSE(f.close());
  EXPECT_THROW(LineFile("/nonexistent-dir/x.csv"), std::runtime_error);
}

TEST(WriteWholeFile, WritesOrThrowsNamingTheFile) {
  const fs::path p = tempFile("whole.json");
  scv::common::writeWholeFile(p.string(), "{}\n");
  EXPECT_EQ(slurp(p), "{}\n");
  try {
    scv::common::writeWholeFile("/dev/full", "{}\n");
    ADD_FAILURE() << "no error on /dev/full";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "/dev/full: No space left on device");
  }
  EXPECT_TRUE(fs::exists("/dev/full")) << "a device named as the output is never removed";
}
