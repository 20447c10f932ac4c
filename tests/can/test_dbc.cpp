#include <gtest/gtest.h>

#include "scv/can/dbc.hpp"
#include "scv/can/frame.hpp"

using namespace scv::can;

namespace {
const std::string kDbcPath = std::string(SCV_CONFIG_DIR) + "/can/supercav.dbc";

std::string errorOf(const std::string& text) {
  try {
    parseDbc(text, "t.dbc");
  } catch (const CanConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Dbc, ProjectFileDefinesTheThreeMessages) {
  const Dbc dbc = loadDbc(kDbcPath);
  ASSERT_EQ(dbc.messages.size(), 3u);
  const MessageDef* cmd = dbc.findMessage("FIN_CMD");
  ASSERT_NE(cmd, nullptr);
  EXPECT_EQ(cmd->id, 0x110u);
  EXPECT_EQ(cmd->dlc, 8);
  EXPECT_EQ(cmd->transmitter, "GATEWAY");
  const SignalDef* f = cmd->findSignal("FinDeflectionCmd");
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->start_bit, 0);
  EXPECT_EQ(f->length, 16);
  EXPECT_TRUE(f->little_endian);
  EXPECT_TRUE(f->is_signed);
  EXPECT_DOUBLE_EQ(f->factor, 0.0001);
  EXPECT_DOUBLE_EQ(f->minimum, -1.0);
  EXPECT_DOUBLE_EQ(f->maximum, 1.0);
  EXPECT_EQ(f->unit, "rad");
  EXPECT_EQ(dbc.findMessage("ACT_FB")->id, 0x210u);
  EXPECT_EQ(dbc.findMessage("ACT_FB")->signals.size(), 13u);
  EXPECT_EQ(dbc.findMessage("GW_HEARTBEAT")->id, 0x710u);
  EXPECT_EQ(dbc.findMessage(0x210, false)->name, "ACT_FB");
  EXPECT_EQ(dbc.findMessage(0x210, true), nullptr);
}

TEST(Dbc, ParsesMotorolaExtendedIdsAndSkipsOtherSections) {
  const std::string text =
      "VERSION \"x\"\n\nNS_ :\n\tCM_\n\tBA_\n\nBS_:\nBU_: A B\n"
      "BO_ 2147484160 EXT: 4 A\n"  // 0x80000200: extended id 0x200
      " SG_ Be : 7|12@0- (0.5,-1) [0|0] \"m\" B\n"
      " SG_ Le : 20|4@1+ (1,0) [0|15] \"\" B\n"
      "CM_ \"a comment\nthat spans lines; BO_ 1 X: 8 A inside it is not a message\";\n"
      "BA_DEF_ \"x\" INT 0 1;\nVAL_ 2147484160 Le 0 \"zero\" ;\n";
  const Dbc dbc = parseDbc(text, "t.dbc");
  ASSERT_EQ(dbc.messages.size(), 1u);
  const MessageDef& m = dbc.messages[0];
  EXPECT_TRUE(m.extended);
  EXPECT_EQ(m.id, 0x200u);
  EXPECT_EQ(m.dlc, 4);
  const SignalDef& be = m.signals[0];
  EXPECT_FALSE(be.little_endian);
  EXPECT_TRUE(be.is_signed);
  EXPECT_DOUBLE_EQ(be.offset, -1.0);
  EXPECT_EQ(be.line, 10);
}

TEST(Dbc, ErrorsNameFileAndLine) {
  EXPECT_EQ(errorOf("BO_ 16 A: 8 N\n SG_ S : 0|8@1+ (1,0) [0|1] \"\" N\n SG_ T : 4|8@1+ (1,0) [0|1] \"\" N\n"),
            "t.dbc:3: signal T overlaps another signal of A at bit 4");
  EXPECT_EQ(errorOf("BO_ 16 A: 2 N\n SG_ S : 8|9@1+ (1,0) [0|1] \"\" N\n"),
            "t.dbc:2: signal S does not fit the 2-byte frame of A");
  // Motorola: start bit 3 with 8 bits runs 3..0 then 15..12 -> fits 2 bytes, not 1.
  EXPECT_EQ(errorOf("BO_ 16 A: 1 N\n SG_ S : 3|8@0+ (1,0) [0|1] \"\" N\n"),
            "t.dbc:2: signal S does not fit the 1-byte frame of A");
  EXPECT_EQ(errorOf("BO_ 16 A: 2 N\n SG_ S : 3|8@0+ (1,0) [0|1] \"\" N\n"), "");
  EXPECT_NE(errorOf("BO_ 16 A: 8 N\n SG_ S : 0|8@1+ (1;0) [0|1] \"\" N\n").find("t.dbc:2: malformed SG_"),
            std::string::npos);
  EXPECT_EQ(errorOf("BO_ 16 A: 8 N\n SG_ S m1 : 0|8@1+ (1,0) [0|1] \"\" N\n"),
            "t.dbc:2: signal S: multiplexing ('m1') is not supported");
  EXPECT_EQ(errorOf("BO_ 16 A: 8 N\nBO_ 16 B: 8 N\n"), "t.dbc:2: duplicate message id 16 (A at line 1)");
  EXPECT_EQ(errorOf("BO_ 16 A: 8 N\nBO_ 17 A: 8 N\n"), "t.dbc:2: duplicate message name A (first at line 1)");
  EXPECT_EQ(errorOf("BO_ 2048 A: 8 N\n"), "t.dbc:1: message id 2048 out of range (11-bit, or bit 31 set for 29-bit)");
  EXPECT_EQ(errorOf("BO_ 16 A: 9 N\n"), "t.dbc:1: message A: dlc 9 not in 0..8 (classic CAN)");
  // numbers beyond int/long long name the field and line, not the C++ library's "stoi"
  EXPECT_EQ(errorOf("BO_ 16 A: 99999999999 N\n"), "t.dbc:1: message A: dlc 99999999999 not in 0..8 (classic CAN)");
  EXPECT_EQ(errorOf("BO_ 99999999999999999999 A: 8 N\n"),
            "t.dbc:1: message id 99999999999999999999 out of range (11-bit, or bit 31 set for 29-bit)");
  EXPECT_EQ(errorOf("BO_ 16 A: 8 N\n SG_ S : 0|99999999999@1+ (1,0) [0|1] \"\" N\n"),
            "t.dbc:2: signal S: length 99999999999 not in 1..64");
  EXPECT_EQ(errorOf("BO_ 16 A: 8 N\n SG_ S : 99999999999|8@1+ (1,0) [0|1] \"\" N\n"),
            "t.dbc:2: signal S: start bit 99999999999 not in 0..63");
  EXPECT_EQ(errorOf("BO_ 16 A: 8 N\n SG_ S : 0|8@1+ (0,0) [0|1] \"\" N\n"), "t.dbc:2: signal S: factor must not be 0");
  EXPECT_EQ(errorOf("BO_ 16 A: 8 N\n SG_ S : 0|8@1+ (1,0) [2|1] \"\" N\n"), "t.dbc:2: signal S: minimum > maximum");
  EXPECT_EQ(errorOf(" SG_ S : 0|8@1+ (1,0) [0|1] \"\" N\n"), "t.dbc:1: SG_ outside a BO_ message");
  EXPECT_EQ(errorOf("BO_ 16 A: 8 N\nFOO_ bar\n"), "t.dbc:2: unknown DBC statement 'FOO_'");
  EXPECT_EQ(errorOf("CM_ \"never closed\n"), "t.dbc:1: unterminated string");
}

TEST(Dbc, MissingFileIsAConfigError) {
  try {
    loadDbc("/nonexistent/x.dbc");
    FAIL() << "no error";
  } catch (const CanConfigError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/x.dbc: cannot open DBC file");
  }
}

// An endless stream (/dev/zero) is refused at the size cap, not read into memory whole.
TEST(Dbc, EndlessInputIsRefusedAtTheSizeCap) {
  try {
    (void)loadDbc("/dev/zero");
    FAIL() << "accepted /dev/zero";
  } catch (const CanConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/zero: larger than 16 MiB"), std::string::npos) << e.what();
  }
}

// GenMsgCycleTime: the project DBC gives the bench's real periods (the control period for FIN_CMD,
// the servo's period for ACT_FB, the heartbeat period), and distinct E2E data IDs.
TEST(Dbc, ProjectFileHasCycleTimesAndDataIds) {
  const Dbc dbc = loadDbc(kDbcPath);
  ASSERT_TRUE(dbc.findMessage("FIN_CMD")->cycleTimeS());
  EXPECT_DOUBLE_EQ(*dbc.findMessage("FIN_CMD")->cycleTimeS(), 0.008);
  EXPECT_DOUBLE_EQ(*dbc.findMessage("ACT_FB")->cycleTimeS(), 0.008);
  EXPECT_DOUBLE_EQ(*dbc.findMessage("GW_HEARTBEAT")->cycleTimeS(), 0.1);
  EXPECT_EQ(dbc.findMessage("FIN_CMD")->attribute("E2EDataID"), 0x1110);
  EXPECT_EQ(dbc.findMessage("ACT_FB")->attribute("E2EDataID"), 0x1120);
  EXPECT_EQ(dbc.findMessage("GW_HEARTBEAT")->attribute("E2EDataID"), 0x1170);
  const AttributeDef* a = dbc.findAttribute("GenMsgCycleTime");
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->object, "BO_");
  EXPECT_EQ(a->type, "INT");
}

TEST(Dbc, AttributesAreParsedWithDefaultsAndChecked) {
  const std::string head =
      "BO_ 16 A: 8 N\n SG_ S : 0|8@1+ (1,0) [0|1] \"\" N\nBO_ 17 B: 8 N\n"
      "BA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 10000;\nBA_DEF_ \"BusType\" STRING ;\n"
      "BA_DEF_ BO_ \"GenMsgSendType\" ENUM \"Cyclic\",\"Event\";\nBA_DEF_ SG_ \"GenSigStartValue\" FLOAT -1 1;\n"
      "BA_DEF_DEF_ \"GenMsgCycleTime\" 0;\n";
  const Dbc dbc = parseDbc(head +
                               "BA_ \"BusType\" \"CAN\";\nBA_ \"GenMsgCycleTime\" BO_ 16 20;\n"
                               "BA_ \"GenMsgSendType\" BO_ 17 \"Event\";\nBA_ \"GenSigStartValue\" SG_ 16 S 0.5;\n",
                           "t.dbc");
  EXPECT_DOUBLE_EQ(*dbc.findMessage("A")->cycleTimeS(), 0.02);
  EXPECT_DOUBLE_EQ(*dbc.findMessage("B")->cycleTimeS(), 0.0);         // the default
  EXPECT_EQ(dbc.findMessage("B")->attribute("GenMsgSendType"), 1.0);  // ENUM index
  EXPECT_EQ(errorOf(head + "BA_ \"GenMsgCycleTime\" BO_ 16 -5;\n"),
            "t.dbc:9: attribute GenMsgCycleTime: -5 not in 0..10000 (BA_DEF_ at line 4)");
  EXPECT_EQ(errorOf(head + "BA_ \"GenMsgCycleTime\" BO_ 16 2.5;\n"),
            "t.dbc:9: attribute GenMsgCycleTime: 2.5 is not an integer");
  EXPECT_EQ(errorOf(head + "BA_ \"GenMsgCycleTime\" BO_ 99 10;\n"),
            "t.dbc:9: attribute GenMsgCycleTime: no message with id 99");
  EXPECT_EQ(errorOf(head + "BA_ \"CycleTime\" BO_ 16 10;\n"),
            "t.dbc:9: attribute CycleTime is not defined (no BA_DEF_)");
  EXPECT_EQ(errorOf(head + "BA_ \"GenMsgCycleTime\" 10;\n"),
            "t.dbc:9: attribute GenMsgCycleTime is defined for BO_ (line 4), not for the network");
  EXPECT_EQ(errorOf(head + "BA_ \"GenMsgCycleTime\" BO_ 16 \"fast\";\n"),
            "t.dbc:9: attribute GenMsgCycleTime: expected a number, not a string");
  EXPECT_EQ(errorOf(head + "BA_ \"GenMsgCycleTime\" BO_ 16 10;\nBA_ \"GenMsgCycleTime\" BO_ 16 20;\n"),
            "t.dbc:10: attribute GenMsgCycleTime given twice for message A");
  EXPECT_EQ(errorOf(head + "BA_ \"GenMsgCycleTime\" BO_ 16 10\n"), "t.dbc:9: BA_ must end with ';' on its line");
  EXPECT_EQ(errorOf(head + "BA_ \"GenMsgSendType\" BO_ 16 \"Often\";\n"),
            "t.dbc:9: attribute GenMsgSendType: 'Often' is not one of its ENUM values");
  EXPECT_EQ(errorOf("BA_DEF_ BO_ \"GenMsgCycleTime\" FLOAT 0 100;\n"),
            "t.dbc:1: BA_DEF_ GenMsgCycleTime must be 'BA_DEF_ BO_ \"GenMsgCycleTime\" INT <min >= 0> <max>;' (ms)");
  EXPECT_EQ(errorOf("BA_DEF_ BO_ \"X\" INT 5 1;\n"), "t.dbc:1: BA_DEF_ X: minimum > maximum");
  EXPECT_EQ(errorOf("BA_DEF_ BO_ \"X\" INT 0 1;\nBA_DEF_ BO_ \"X\" INT 0 1;\n"),
            "t.dbc:2: duplicate attribute X (first at line 1)");
  EXPECT_EQ(errorOf("BA_DEF_ BO_ \"X\" REAL 0 1;\n"),
            "t.dbc:1: BA_DEF_ X: unknown type 'REAL' (INT, HEX, FLOAT, STRING, ENUM)");
}
