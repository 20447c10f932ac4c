// Signal codec: bit layouts checked against bytes worked out by hand from the DBC bit numbering,
// saturation at and beyond the limits, and the CRC against published check values.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "scv/can/codec.hpp"

using namespace scv::can;

namespace {
SignalDef sig(int start, int len, bool le, bool sgn, double factor, double offset, double mn, double mx) {
  SignalDef s;
  s.name = "S";
  s.start_bit = start;
  s.length = len;
  s.little_endian = le;
  s.is_signed = sgn;
  s.factor = factor;
  s.offset = offset;
  s.minimum = mn;
  s.maximum = mx;
  return s;
}
const uint8_t* bytes(const char* s) { return reinterpret_cast<const uint8_t*>(s); }
}  // namespace

TEST(Crc8SaeJ1850, PublishedCheckValues) {
  // Catalogue check value (CRC-8/SAE-J1850) and the AUTOSAR CRC library's example table.
  EXPECT_EQ(crc8SaeJ1850(bytes("123456789"), 9), 0x4B);
  const std::vector<std::pair<std::vector<uint8_t>, uint8_t>> table = {
      {{0x00, 0x00, 0x00, 0x00}, 0x59},
      {{0xF2, 0x01, 0x83}, 0x37},
      {{0x0F, 0xAA, 0x00, 0x55}, 0x79},
      {{0x00, 0xFF, 0x55, 0x11}, 0xB8},
      {{0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF}, 0xCB},
      {{0x92, 0x6B, 0x55}, 0x8C},
      {{0xFF, 0xFF, 0xFF, 0xFF}, 0x74}};
  for (const auto& [data, crc] : table) EXPECT_EQ(crc8SaeJ1850(data.data(), data.size()), crc);
}

TEST(SignalCodec, IntelSignedMatchesHandLayout) {
  const SignalDef s = sig(0, 16, true, true, 0.0001, 0, -0.5236, 0.5236);
  uint8_t d[8] = {};
  EncodedSignal e = encodeSignal(d, s, -0.032);  // raw -320 = 0xFEC0, LSB first
  EXPECT_FALSE(e.saturated);
  EXPECT_EQ(d[0], 0xC0);
  EXPECT_EQ(d[1], 0xFE);
  EXPECT_DOUBLE_EQ(decodeSignal(d, s), -0.032);
  encodeSignal(d, s, 0.1);  // raw 1000 = 0x03E8
  EXPECT_EQ(d[0], 0xE8);
  EXPECT_EQ(d[1], 0x03);
}

TEST(SignalCodec, IntelFieldInsideByteLeavesNeighboursAlone) {
  const SignalDef s = sig(52, 4, true, false, 1, 0, 0, 15);  // high nibble of byte 6
  uint8_t d[8] = {0, 0, 0, 0, 0, 0, 0x0F, 0};
  encodeSignal(d, s, 9);
  EXPECT_EQ(d[6], 0x9F);
  EXPECT_DOUBLE_EQ(decodeSignal(d, s), 9);
}

TEST(SignalCodec, MotorolaMatchesHandLayout) {
  // start 7 (MSB = byte 0 bit 7), 12 bits: byte0 = raw >> 4, byte1 high nibble = raw & 0xF.
  const SignalDef s = sig(7, 12, false, true, 0.5, -1, 0, 0);
  uint8_t d[8] = {};
  encodeSignal(d, s, 100);  // raw (100 + 1) / 0.5 = 202 = 0x0CA
  EXPECT_EQ(d[0], 0x0C);
  EXPECT_EQ(d[1], 0xA0);
  EXPECT_DOUBLE_EQ(decodeSignal(d, s), 100);
  encodeSignal(d, s, -500);  // raw -998 -> 12-bit two's complement 0xC1A
  EXPECT_EQ(d[0], 0xC1);
  EXPECT_EQ(d[1], 0xA0);
  EXPECT_DOUBLE_EQ(decodeSignal(d, s), -500);
}

TEST(SignalCodec, SaturatesAtTheDbcLimitsNeverWraps) {
  const SignalDef s = sig(0, 16, true, true, 0.0001, 0, -0.5236, 0.5236);
  uint8_t d[8] = {};
  EXPECT_FALSE(encodeSignal(d, s, 0.5236).saturated);
  EXPECT_DOUBLE_EQ(decodeSignal(d, s), 0.5236);
  EXPECT_FALSE(encodeSignal(d, s, -0.5236).saturated);
  EXPECT_DOUBLE_EQ(decodeSignal(d, s), -0.5236);
  for (double v : {0.52361, 1.0, 3.3, 1e9, std::numeric_limits<double>::max()}) {
    EXPECT_TRUE(encodeSignal(d, s, v).saturated) << v;
    EXPECT_DOUBLE_EQ(decodeSignal(d, s), 0.5236) << v;
    EXPECT_TRUE(encodeSignal(d, s, -v).saturated) << v;
    EXPECT_DOUBLE_EQ(decodeSignal(d, s), -0.5236) << v;
  }
}

TEST(SignalCodec, SaturatesAtTheRawRangeWhenTheDbcRangeIsWider) {
  const SignalDef u8 = sig(8, 8, true, false, 1, 0, 0, 1000);
  uint8_t d[8] = {};
  EXPECT_FALSE(encodeSignal(d, u8, 255).saturated);
  EXPECT_EQ(d[1], 255);
  EXPECT_TRUE(encodeSignal(d, u8, 256).saturated);
  EXPECT_EQ(d[1], 255);                                    // 256 would wrap to 0
  const SignalDef s8 = sig(0, 8, true, true, 1, 0, 0, 0);  // [0|0]: the raw range -128..127
  EXPECT_EQ(physicalRange(s8), std::make_pair(-128.0, 127.0));
  EXPECT_TRUE(encodeSignal(d, s8, 128).saturated);
  EXPECT_EQ(d[0], 0x7F);
  EXPECT_TRUE(encodeSignal(d, s8, -129).saturated);
  EXPECT_EQ(d[0], 0x80);
  EXPECT_FALSE(encodeSignal(d, s8, -128).saturated);
}

TEST(SignalCodec, NanIsFlaggedInvalidAndEncodesTheClampOfZero) {
  const SignalDef s = sig(0, 16, true, true, 0.0001, 0, -0.5236, 0.5236);
  uint8_t d[8] = {0xAA, 0xAA};
  const EncodedSignal e = encodeSignal(d, s, std::nan(""));
  EXPECT_TRUE(e.invalid);
  EXPECT_DOUBLE_EQ(decodeSignal(d, s), 0.0);
  const SignalDef pos = sig(0, 8, true, false, 1, 10, 10, 20);
  EXPECT_TRUE(encodeSignal(d, pos, INFINITY).invalid);
  EXPECT_DOUBLE_EQ(decodeSignal(d, pos), 10.0);
}

TEST(SignalCodec, SixtyFourBitRoundTrip) {
  const SignalDef s = sig(0, 64, true, false, 1, 0, 0, 0);
  uint8_t d[8] = {};
  insertRaw(d, s, 0x0123456789ABCDEFULL);
  EXPECT_EQ(d[0], 0xEF);
  EXPECT_EQ(d[7], 0x01);
  EXPECT_EQ(extractRaw(d, s), 0x0123456789ABCDEFULL);
}

TEST(MessageCodec, UnknownSignalIsAnError) {
  MessageDef m;
  m.name = "M";
  m.signals.push_back(sig(0, 8, true, false, 1, 0, 0, 255));
  MessageCodec c(m);
  EXPECT_THROW(c.encode({{"Nope", 1}}), CanConfigError);
  std::vector<std::string> sat;
  const CanFrame f = c.encode({{"S", 300}}, &sat);
  ASSERT_EQ(sat.size(), 1u);
  EXPECT_EQ(f.data[0], 255);
}
