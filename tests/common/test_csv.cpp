#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "scv/common/csv.hpp"
#include "test_util.hpp"

using scv::common::CsvError;
using scv::common::CsvWriter;
using scv::common::formatNumber;
using scv::common::readCsv;

namespace {
template <class F>
CsvError expectCsvError(F&& f) {
  try {
    f();
  } catch (const CsvError& e) {
    return e;
  }
  ADD_FAILURE() << "no CsvError thrown";
  return CsvError("", -1, "");
}
}  // namespace

TEST(FormatNumber, ShortestRoundTrip) {
  for (double v :
       {0.0, 1.0, -2.5, 0.1, 1.0 / 3.0, 6.02214076e23, 5e-324, std::numeric_limits<double>::max(), -0.099326, 1e-17}) {
    const auto s = formatNumber(v);
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;  // strtod: stod throws on subnormals
  }
  EXPECT_EQ(formatNumber(0.1), "0.1");
  EXPECT_EQ(formatNumber(3.0), "3");
  EXPECT_EQ(formatNumber(-1.0), "-1");
  EXPECT_EQ(formatNumber(std::nan("")), "nan");
  EXPECT_EQ(formatNumber(-INFINITY), "-inf");
}

TEST(CsvWriter, WritesHeaderRowsAndIsByteIdenticalOnRerun) {
  auto dir = scv::test::scratchDir();
  const auto write = [&](const std::string& p) {
    CsvWriter w(p, {"t", "z", "contact"});
    for (int k = 0; k < 50; ++k) w.writeRow({k * 0.0005, std::sin(k * 0.1) / 7.0, static_cast<double>(k % 3 - 1)});
    w.flush();
    EXPECT_EQ(w.rowsWritten(), 50u);
  };
  write((dir / "a.csv").string());
  write((dir / "b.csv").string());
  const auto a = scv::test::readFile((dir / "a.csv").string());
  EXPECT_EQ(a, scv::test::readFile((dir / "b.csv").string()));
  EXPECT_EQ(a.substr(0, 25), "t,z,contact\n0,0,-1\n5e-04,");  // shortest form, not fixed
  // And it reads back exactly.
  auto t = readCsv((dir / "a.csv").string(), {"t", "z", "contact"});
  ASSERT_EQ(t.rows.size(), 50u);
  EXPECT_EQ(t.rows[17][1], std::sin(17 * 0.1) / 7.0);
  EXPECT_EQ(t.lines[0], 2);
}

TEST(CsvWriter, RejectsWrongRowSizeAndUnwritablePath) {
  auto dir = scv::test::scratchDir();
  CsvWriter w((dir / "a.csv").string(), {"a", "b"});
  EXPECT_THROW(w.writeRow({1.0}), std::invalid_argument);
  EXPECT_THROW(CsvWriter("/nonexistent/dir/a.csv", {"a"}), std::runtime_error);
  EXPECT_THROW(CsvWriter((dir / "b.csv").string(), {}), std::invalid_argument);
  EXPECT_THROW(CsvWriter((dir / "c.csv").string(), {"a", "b,c"}), std::invalid_argument);
  EXPECT_THROW(CsvWriter((dir / "d.csv").string(), {"a", ""}), std::invalid_argument);
}

TEST(ReadCsv, ParsesWithSpacesCrlfBlankLinesAndColumnAccess) {
  auto dir = scv::test::scratchDir();
  auto p = scv::test::writeFile(dir / "u.csv", "t, delta_f ,delta_c\r\n0, 0.1, -0.03\r\n\r\n0.5,+1e-2,2\r\n\n");
  auto t = readCsv(p, {"t", "delta_f", "delta_c"});
  ASSERT_EQ(t.header, (std::vector<std::string>{"t", "delta_f", "delta_c"}));
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.lines, (std::vector<int>{2, 4}));
  EXPECT_DOUBLE_EQ(t.rows[1][1], 0.01);
  EXPECT_EQ(t.column("delta_c"), 2u);
  EXPECT_TRUE(t.hasColumn("t"));
  EXPECT_FALSE(t.hasColumn("x"));
  EXPECT_EQ(t.columnValues("t"), (std::vector<double>{0.0, 0.5}));
  EXPECT_THROW(t.column("x"), std::out_of_range);
}

TEST(ReadCsv, ErrorsNameFileAndLine) {
  auto dir = scv::test::scratchDir();
  struct Case {
    std::string text;
    int line;
    std::string reason;
  };
  const std::vector<Case> cases = {
      {"t,delta_f\n0,1\n", 1, "missing column 'delta_c'"},
      {"t,delta_f,delta_c\n0,1,2\n1,abc,2\n", 3, "column 'delta_f': 'abc' is not a number"},
      {"t,delta_f,delta_c\n0,1,2\n1,nan,2\n", 3, "column 'delta_f': non-finite value 'nan'"},
      {"t,delta_f,delta_c\n0,1,2\n1,2,inf\n", 3, "column 'delta_c': non-finite value 'inf'"},
      {"t,delta_f,delta_c\n0,1,1e999\n", 2, "column 'delta_c': non-finite value '1e999'"},
      {"t,delta_f,delta_c\n0,1\n", 2, "expected 3 cells, got 2"},
      {"t,delta_f,delta_c\n0,1,2,3\n", 2, "expected 3 cells, got 4"},
      {"t,delta_f,delta_c\n0,,2\n", 2, "column 'delta_f': '' is not a number"},
      {"t,delta_f,delta_c\n0,1.5x,2\n", 2, "column 'delta_f': '1.5x' is not a number"},
      {"t,t,delta_f,delta_c\n", 1, "duplicate column 't'"},
      {"t,,delta_c\n", 1, "empty column name in header"},
      {"", 1, "empty file, expected a header line"},
      {"\nt,delta_f,delta_c\n", 1, "expected a header line, got an empty line"},
  };
  int i = 0;
  for (const auto& c : cases) {
    auto p = scv::test::writeFile(dir / ("c" + std::to_string(i++) + ".csv"), c.text);
    auto e = expectCsvError([&] { readCsv(p, {"t", "delta_f", "delta_c"}); });
    EXPECT_EQ(e.file, p);
    EXPECT_EQ(e.line, c.line) << c.text;
    EXPECT_EQ(e.reason, c.reason) << c.text;
    EXPECT_EQ(std::string(e.what()), p + ":" + std::to_string(c.line) + ": " + c.reason);
  }
  auto e = expectCsvError([&] { readCsv((dir / "missing.csv").string()); });
  EXPECT_EQ(e.line, 0);
  EXPECT_EQ(e.reason, "cannot open file");
}

// A stream without newlines (/dev/zero) is refused at the line cap, naming the line.
TEST(CsvReader, EndlessLineIsRefusedAtTheLineCap) {
  try {
    (void)readCsv("/dev/zero");
    FAIL() << "accepted /dev/zero";
  } catch (const CsvError& e) {
    EXPECT_EQ(e.line, 1);
    EXPECT_NE(e.reason.find("line longer than 1048576 bytes"), std::string::npos) << e.what();
  }
}
