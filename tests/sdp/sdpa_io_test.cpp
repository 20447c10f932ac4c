// SDPA .dat-s reader/writer: exact round trip, accepted header variants, malformed files rejected
// with the offending line.
#include <gtest/gtest.h>

#include <sstream>

#include "random_sdp.hpp"
#include "scv/sdp/sdpa_io.hpp"

using namespace scv::sdp;

namespace {

void expectSameProblem(const SdpProblem& a, const SdpProblem& b) {
  ASSERT_EQ(a.block_sizes, b.block_sizes);
  ASSERT_EQ(a.c.size(), b.c.size());
  for (int i = 0; i < a.c.size(); ++i) EXPECT_EQ(a.c[i], b.c[i]) << "c" << i;
  ASSERT_EQ(a.F.size(), b.F.size());
  for (size_t k = 0; k < a.F.size(); ++k) {
    ASSERT_EQ(a.F[k].size(), b.F[k].size()) << "F" << k;
    for (size_t e = 0; e < a.F[k].size(); ++e) {
      EXPECT_EQ(a.F[k][e].block, b.F[k][e].block);
      EXPECT_EQ(a.F[k][e].row, b.F[k][e].row);
      EXPECT_EQ(a.F[k][e].col, b.F[k][e].col);
      EXPECT_EQ(a.F[k][e].value, b.F[k][e].value) << "F" << k << " entry " << e;  // bit-exact
    }
  }
}

// Parses text and returns the error line (-1 if it parsed).
int errorLine(const std::string& text, std::string* what = nullptr) {
  std::istringstream in(text);
  try {
    (void)readSdpa(in, "bad.dat-s");
  } catch (const SdpaParseError& e) {
    if (what) *what = e.what();
    return e.line();
  }
  return -1;
}

const char* kGood =
    "\"a comment\n"       // 1
    "* another\n"         // 2
    "2\n"                 // 3  m
    "2\n"                 // 4  blocks
    "{2, -1}\n"           // 5  sizes
    "1.0 2.0\n"           // 6  c
    "0 1 1 1 1.0\n"       // 7
    "1 1 1 2 0.5\n"       // 8
    "2 2 1 1 1.0D+00\n";  // 9

}  // namespace

TEST(SdpaIo, WriteReadRoundTripIsBitExact) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const SdpProblem p = testgen::randomFeasibleSdp(seed, 7, {3, -4, 5});
    std::ostringstream out;
    writeSdpa(out, p, "round trip\nseed " + std::to_string(seed));
    std::istringstream in(out.str());
    expectSameProblem(p, readSdpa(in, "mem"));
  }
}

TEST(SdpaIo, AcceptsSeparatorsCommentsAndFortranExponents) {
  std::istringstream in(kGood);
  const SdpProblem p = readSdpa(in, "good");
  EXPECT_EQ(p.block_sizes, (std::vector<int>{2, -1}));
  EXPECT_DOUBLE_EQ(p.c[1], 2.0);
  ASSERT_EQ(p.F[2].size(), 1u);
  EXPECT_DOUBLE_EQ(p.F[2][0].value, 1.0);
  EXPECT_EQ(p.F[1][0].row, 0);
  EXPECT_EQ(p.F[1][0].col, 1);
}

TEST(SdpaIo, LowerTriangleEntryNamesTheSameSymmetricEntry) {
  std::istringstream in("1\n1\n2\n1\n1 1 2 1 3.0\n");
  const SdpProblem p = readSdpa(in, "lower");
  ASSERT_EQ(p.F[1].size(), 1u);
  EXPECT_EQ(p.F[1][0].row, 0);
  EXPECT_EQ(p.F[1][0].col, 1);
}

TEST(SdpaIo, MalformedFilesNameTheLine) {
  std::string base = kGood;
  auto withLine = [&](int line, const std::string& replacement) {
    std::istringstream in(base);
    std::string l, out;
    int n = 0;
    while (std::getline(in, l)) out += (++n == line ? replacement : l) + "\n";
    return out;
  };
  std::string what;
  EXPECT_EQ(errorLine(withLine(8, "1 1 1 2 abc"), &what), 8);
  EXPECT_NE(what.find("bad.dat-s:8:"), std::string::npos) << what;
  EXPECT_NE(what.find("abc"), std::string::npos) << what;
  EXPECT_EQ(errorLine(withLine(8, "1 1 1 2")), 8);             // 4 fields
  EXPECT_EQ(errorLine(withLine(8, "3 1 1 2 1.0")), 8);         // matrix 3 > m
  EXPECT_EQ(errorLine(withLine(8, "1 3 1 1 1.0")), 8);         // block 3 > 2
  EXPECT_EQ(errorLine(withLine(8, "1 1 3 1 1.0")), 8);         // row 3 > size 2
  EXPECT_EQ(errorLine(withLine(9, "2 2 1 2 1.0")), 9);         // size-1 diagonal block: col 2 out of range
  EXPECT_EQ(errorLine(withLine(9, "0 1 1 1 2.0"), &what), 9);  // duplicate of line 7
  EXPECT_NE(what.find("line 7"), std::string::npos) << what;
  EXPECT_EQ(errorLine(withLine(5, "{2, x}")), 5);         // block size
  EXPECT_EQ(errorLine(withLine(6, "1.0 nan")), 6);        // objective not finite
  EXPECT_EQ(errorLine(withLine(3, "-2")), 3);             // m not positive
  EXPECT_EQ(errorLine("2\n2\n3 3\n1.0\n"), 4);            // ends inside the header
  EXPECT_EQ(errorLine(withLine(9, "2 2 1 1 1e999")), 9);  // overflow
}

TEST(SdpaIo, OffDiagonalEntryInDiagonalBlockIsRejected) {
  std::string what;
  EXPECT_EQ(errorLine("1\n1\n-3\n1.0\n1 1 1 2 1.0\n", &what), 5);
  EXPECT_NE(what.find("diagonal block"), std::string::npos) << what;
}

TEST(SdpaIo, MissingFileIsAnError) { EXPECT_THROW(readSdpaFile("/nonexistent/x.dat-s"), SdpaParseError); }

// The header as SDPA's manual writes it (its example 1): each header line's numbers followed by
// an annotation, the block structure and c in braces; CSDP reads it. The same problem as the file
// without the annotations, entry for entry.
TEST(SdpaIo, AcceptsTheSdpaManualsAnnotatedHeader) {
  const std::string entries = "0 1 1 1 -11\n0 1 2 2 23\n1 1 1 1 10\n1 1 1 2 4\n2 1 2 2 -8\n3 1 1 2 -8\n3 1 2 2 -2\n";
  std::istringstream plain("3\n1\n2\n48 -8 20\n" + entries);
  const SdpProblem expect = readSdpa(plain, "plain");
  for (const std::string header : {
           "\"Example 1: mDim = 3, nBLOCK = 1, {2}\"\n   3  =  mDIM\n   1  =  nBOLCK\n   2  = bLOCKsTRUCT\n"
           "{48, -8, 20}\n",
           "3=mDIM\n1=nBLOCK\n(2) = bLOCKsTRUCT\n{48, -8, 20} objective\n",  // '=' without spaces
           "* comment\n3 = mDIM\n\"a comment between header lines\n1 = nBLOCK\n{2} = bLOCKsTRUCT\n48 -8 20 = c\n",
       }) {
    std::istringstream in(header + entries);
    SCOPED_TRACE(header);
    expectSameProblem(expect, readSdpa(in, "annotated"));
  }
  // a three-block structure written with braces and its annotation, as in SDPA's manual
  std::istringstream three("2 = mDIM\n3 = nBLOCK\n{2, 3, -2} = bLOCKsTRUCT\n{1.0, 2.0}\n1 3 2 2 1.0\n");
  const SdpProblem p = readSdpa(three, "three");
  EXPECT_EQ(p.block_sizes, (std::vector<int>{2, 3, -2}));
  EXPECT_EQ(p.c[1], 2.0);
  ASSERT_EQ(p.F[1].size(), 1u);
  EXPECT_EQ(p.F[1][0].block, 2);
}

// Text is a comment only after a complete header item: inside one (a block structure or c
// cut short by text) it is still an error on its line, as is text before a line's numbers.
TEST(SdpaIo, AnnotationsDoNotHideMalformedHeaders) {
  std::string what;
  EXPECT_EQ(errorLine("2 = mDIM\n2 = nBLOCK\n{2, x} = bLOCKsTRUCT\n1.0 2.0\n", &what), 3);
  EXPECT_NE(what.find("block size 'x'"), std::string::npos) << what;
  EXPECT_EQ(errorLine("2 = mDIM\n1 = nBLOCK\n2\n1.0 oops 2.0\n", &what), 4);
  EXPECT_NE(what.find("'oops'"), std::string::npos) << what;
  EXPECT_EQ(errorLine("mDIM = 2\n1\n2\n1.0 2.0\n", &what), 1);
  EXPECT_NE(what.find("number of variables"), std::string::npos) << what;
  // a number after the complete objective is not an annotation
  EXPECT_EQ(errorLine("1 = mDIM\n1 = nBLOCK\n2\n1.0 5.0\n", &what), 4);
  EXPECT_NE(what.find("after the objective vector"), std::string::npos) << what;
  // comment lines are header lines only: among the entries they are malformed entries
  EXPECT_EQ(errorLine("1\n1\n2\n1.0\n1 1 1 1 1.0\n* late comment\n"), 6);
}

// Bounded reads: a stream without newlines (/dev/zero, a binary file) stops at the line cap, and a
// short file declaring a block whose solve would need more than the memory limit is refused at its
// block structure, before an entry is read; a raised limit lets the same header through.
TEST(SdpaIo, LongLinesAndOversizedProblemsAreRefusedBeforeTheyAreRead) {
  SdpaLimits small;
  small.max_line_bytes = 4096;
  std::istringstream endless(std::string(8192, '\0'));
  try {
    readSdpa(endless, "zeros", small);
    ADD_FAILURE() << "an 8 KiB line accepted with a 4 KiB cap";
  } catch (const SdpaParseError& e) {
    EXPECT_EQ(e.line(), 1);
    EXPECT_NE(std::string(e.what()).find("longer than 4096 bytes"), std::string::npos) << e.what();
  }
  const std::string huge = "1\n1\n20000\n1.0\n";  // one 20000 x 20000 block: ~90 GiB to solve
  std::string what;
  EXPECT_EQ(errorLine(huge, &what), 3);
  EXPECT_NE(what.find("needs about"), std::string::npos) << what;
  EXPECT_NE(what.find("limit of 4096 MiB"), std::string::npos) << what;
  SdpaLimits raised;
  raised.max_solve_bytes = 1e12;
  std::istringstream in(huge);
  EXPECT_EQ(readSdpa(in, "huge", raised).block_sizes, (std::vector<int>{20000}));
  // the estimate follows the measured peak (~30 block-sized matrices) and the Schur complement
  EXPECT_DOUBLE_EQ(estimatedSolveBytes({1000}, 1), 8.0 * (30.0 * 1e6 + 3.0));
  EXPECT_DOUBLE_EQ(estimatedSolveBytes({-5, 2}, 10), 8.0 * (30.0 * 9 + 300.0));
}
