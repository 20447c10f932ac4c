#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>

#include "scv/control/controller.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/params.hpp"

using namespace scv::control;

TEST(ControllerFactory, BuildsTheBaselineAndRejectsUnknownNames) {
  const scv::model::VehicleParams p;
  ControllerContext ctx;
  ctx.model = scv::model::discretize(scv::model::buildLpvModel(p), 0.008, "zoh");
  const auto names = controllerNames();
  ASSERT_NE(std::find(names.begin(), names.end(), "baseline"), names.end());
  const auto c = makeController("baseline", YAML::Load("controller: baseline"), ctx);
  EXPECT_EQ(c->name(), "baseline");
  try {
    makeController("pid", YAML::Node(), ctx);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pid"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("baseline"), std::string::npos);  // lists the valid names
  }
}

// controllerNames() (controller_config.cpp, what a scenario may name) and the factory's table are
// two lists: every listed name must build.
TEST(ControllerFactory, BuildsEveryListedController) {
  const scv::model::VehicleParams p;
  ControllerContext ctx;
  ctx.model = scv::model::discretize(scv::model::buildLpvModel(p), 0.008, "zoh");
  for (const std::string& name : controllerNames()) {
    const auto c = makeController(name, YAML::Load("controller: " + name), ctx);
    ASSERT_NE(c, nullptr) << name;
    EXPECT_EQ(c->name(), name);
  }
}

TEST(ControllerStatusNames, AreStableAndDistinct) {
  EXPECT_STREQ(toString(ControllerStatus::kOk), "ok");
  EXPECT_STREQ(toString(ControllerStatus::kFallback), "fallback");
  EXPECT_STREQ(toString(ControllerStatus::kInfeasible), "infeasible");
  EXPECT_STREQ(toString(ControllerStatus::kTimeout), "timeout");
  EXPECT_STREQ(toString(ControllerStatus::kInvalidInput), "invalid_input");
  EXPECT_STREQ(toString(ControllerStatus::kNotReady), "not_ready");
}
