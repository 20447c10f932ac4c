#include <gtest/gtest.h>

#include "scv/faults/fault_cli.hpp"

using namespace scv::faults;

namespace {
std::string errorOf(const std::vector<std::string>& args, std::string* field = nullptr) {
  try {
    parseInjectArgs(args, "live-1");
  } catch (const FaultError& e) {
    if (field) *field = e.field;
    return e.what();
  }
  return "";
}
}  // namespace

TEST(InjectArgs, ParsesKindTargetDurationIdAndParametersInBothForms) {
  auto c =
      parseInjectArgs({"spikes", "--target", "q", "--for", "2.5", "amplitude=0.3", "--probability", "0.1"}, "live-1");
  EXPECT_EQ(c.action, FaultCommand::Action::kInject);
  EXPECT_EQ(c.spec.id, "live-1");
  EXPECT_EQ(c.spec.kind, "sensor.spikes");
  EXPECT_EQ(c.spec.target, "q");
  EXPECT_EQ(c.spec.duration_s, 2.5);
  EXPECT_DOUBLE_EQ(c.spec.params.at("amplitude"), 0.3);
  EXPECT_DOUBLE_EQ(c.spec.params.at("probability"), 0.1);
  EXPECT_DOUBLE_EQ(c.spec.start_s, 0.0);  // on receipt
  c = parseInjectArgs({"process.kill", "--target=mpc", "--id", "k1", "--at=3"}, "live-1");
  EXPECT_EQ(c.spec.id, "k1");
  EXPECT_DOUBLE_EQ(c.spec.start_s, 3.0);
  EXPECT_FALSE(c.spec.duration_s);
  EXPECT_DOUBLE_EQ(c.spec.params.at("signal"), 9.0);
}

TEST(InjectArgs, RejectsWithTheValidNamesListed) {
  std::string field;
  EXPECT_NE(errorOf({"wobble", "--target", "z"}, &field).find("valid kinds: sensor.bias"), std::string::npos);
  EXPECT_EQ(field, "kind");
  EXPECT_NE(
      errorOf({"comm.drop", "--target", "sensors"}, &field).find("valid targets: truth, sensor, command, actuator"),
      std::string::npos);
  EXPECT_NE(errorOf({"comm.drop", "--target", "sensor", "p=0.1"}, &field).find("valid parameters: probability"),
            std::string::npos);
  EXPECT_EQ(field, "params.p");
  EXPECT_NE(errorOf({"comm.drop"}, &field).find("missing --target; valid targets for comm.drop: truth"),
            std::string::npos);
  EXPECT_NE(errorOf({"--target", "z"}).find("missing fault kind"), std::string::npos);
  EXPECT_NE(errorOf({"bias", "--target", "z", "--for"}).find("--for needs a value"), std::string::npos);
  EXPECT_NE(errorOf({"bias", "--target", "z", "--for", "soon"}).find("--for must be a number"), std::string::npos);
  EXPECT_NE(errorOf({"bias", "--target", "z", "--for", "-1"}, &field).find("duration_s must be > 0"),
            std::string::npos);
  EXPECT_NE(errorOf({"bias", "nan", "--target", "z"}).find("unexpected argument 'nan'"), std::string::npos);
}

TEST(ClearArgs, OptionalIdAndNothingElse) {
  EXPECT_TRUE(parseClearArgs({}).spec.id.empty());
  EXPECT_EQ(parseClearArgs({"f2"}).spec.id, "f2");
  EXPECT_EQ(parseClearArgs({"f2"}).action, FaultCommand::Action::kClear);
  EXPECT_THROW(parseClearArgs({"a", "b"}), FaultError);
  EXPECT_THROW(parseClearArgs({"--all"}), FaultError);
}

TEST(InjectUsage, ListsEveryKindWithTargetsAndParameters) {
  const std::string u = injectUsage();
  for (const auto& k : faultKinds()) {
    EXPECT_NE(u.find(k.name + "  --target " + joinNames(k.targets)), std::string::npos) << k.name;
    for (const auto& p : k.params) EXPECT_NE(u.find(p.name + " [" + p.unit + "]"), std::string::npos) << p.name;
  }
  EXPECT_TRUE(wantsHelp({"bias", "--help"}));
  EXPECT_FALSE(wantsHelp({"bias"}));
}
