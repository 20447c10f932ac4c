#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "scv/hil/reference.hpp"

using scv::hil::ReferenceGenerator;
using scv::hil::ReferenceSpec;

TEST(Reference, StepSwitchesAtStartTimeAndOnlyCommandsDepth) {
  ReferenceSpec s;
  s.type = "step";
  s.amplitude_m = 1.0;
  s.start_s = 0.1;
  s.offset_m = 0.5;
  ReferenceGenerator g(s);
  EXPECT_DOUBLE_EQ(g.at(0.0)[0], 0.5);
  EXPECT_DOUBLE_EQ(g.at(0.0999)[0], 0.5);
  EXPECT_DOUBLE_EQ(g.at(0.1)[0], 1.5);
  EXPECT_DOUBLE_EQ(g.at(5.0)[0], 1.5);
  for (double t : {0.0, 0.2}) {
    EXPECT_EQ(g.at(t)[1], 0.0);
    EXPECT_EQ(g.at(t)[2], 0.0);
    EXPECT_EQ(g.at(t)[3], 0.0);
  }
}

TEST(Reference, SineSixPiHasItsPeaksAndZerosWhereExpected) {
  ReferenceSpec s;
  s.type = "sine";
  s.amplitude_m = 1.0;
  s.frequency_hz = 3.0;  // sin(6 pi t)
  ReferenceGenerator g(s);
  EXPECT_NEAR(g.at(1.0 / 12.0)[0], 1.0, 1e-15);   // 6 pi / 12 = pi / 2
  EXPECT_NEAR(g.at(3.0 / 12.0)[0], -1.0, 1e-15);  // 3 pi / 2
  EXPECT_NEAR(g.at(1.0 / 3.0)[0], 0.0, 1e-14);    // 2 pi
  for (double t = 0.0; t < 1.0; t += 0.013) EXPECT_NEAR(g.at(t)[0], std::sin(6.0 * std::numbers::pi * t), 1e-12);
}

TEST(Reference, SineStartsAtStartTime) {
  ReferenceSpec s;
  s.type = "sine";
  s.amplitude_m = 2.0;
  s.frequency_hz = 1.0;
  s.start_s = 0.5;
  ReferenceGenerator g(s);
  EXPECT_EQ(g.at(0.25)[0], 0.0);
  EXPECT_NEAR(g.at(0.75)[0], 2.0, 1e-12);
}

TEST(Reference, ConstantIsTheOffset) {
  ReferenceSpec s;
  s.type = "constant";
  s.offset_m = -0.3;
  ReferenceGenerator g(s);
  EXPECT_EQ(g.at(0.0)[0], -0.3);
  EXPECT_EQ(g.at(10.0)[0], -0.3);
}

TEST(Reference, UnknownTypeIsRejected) {
  ReferenceSpec s;
  s.type = "ramp";
  EXPECT_THROW(ReferenceGenerator{s}, std::invalid_argument);
}
