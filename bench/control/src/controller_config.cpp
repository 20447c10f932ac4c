// The controllers' configuration: the mpc: sections they read and the controller names, apart from
// the controllers themselves so that the scenario loader (and its fuzz target, tests/fuzz) needs none
// of their solvers. factory.cpp builds a controller for every name listed here.
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "scv/common/config.hpp"
#include "scv/control/baseline.hpp"
#include "scv/control/controller.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/control/lmpc.hpp"
#include "scv/control/nmpc.hpp"

namespace scv::control {

std::vector<std::string> controllerNames() { return {"baseline", "lmi-fcv", "lmi-ordinary", "sfc", "lmpc", "nmpc"}; }

namespace {
// A state weight vector Q (4 entries >= 0, the depth's > 0: depth tracking must be in the cost).
Eigen::Vector4d stateWeights(scv::common::ConfigReader& r, const std::string& key, std::vector<double> def,
                             const std::string& depth_reason = "the depth weight must be > 0") {
  const std::vector<double> q = r.numbers(key, std::move(def), 4);
  for (double v : q)
    if (v < 0.0) r.fail(key, "weights must be >= 0");
  if (q[0] <= 0.0) r.fail(key, depth_reason);
  return Eigen::Vector4d(q[0], q[1], q[2], q[3]);
}
// An input weight vector R (2 entries > 0); `reason` is the failure message.
Eigen::Vector2d inputWeights(scv::common::ConfigReader& r, const std::string& key, std::vector<double> def,
                             const std::string& reason = "weights must be > 0") {
  const std::vector<double> w = r.numbers(key, std::move(def), 2);
  for (double v : w)
    if (v <= 0.0) r.fail(key, reason);
  return Eigen::Vector2d(w[0], w[1]);
}
}  // namespace

BaselineConfig parseBaselineConfig(const YAML::Node& mpc, const std::string& file) {
  BaselineConfig c;
  YAML::Node section;  // stays null when absent (a missing key of a const node is not a valid node)
  if (mpc.IsDefined() && mpc.IsMap() && mpc["baseline"]) section = mpc["baseline"];
  scv::common::ConfigReader r(section, file, "mpc.baseline");
  c.q_weights = stateWeights(r, "q_weights", {1.0, 0.01, 1.0, 0.001},
                             "the depth weight must be > 0 (depth tracking would be unobservable in the cost)");
  c.r_weights = inputWeights(r, "r_weights", {1.0, 1.0});
  c.saturation_q_weights = stateWeights(r, "saturation_q_weights", {1.0, 0.1, 10.0, 0.01});
  c.design_vertex = r.integer("design_vertex", -1);
  if (c.design_vertex < -1) r.fail("design_vertex", "must be -1 (the pi = 0 vertex) or a vertex index");
  c.riccati_max_iterations = r.integer("riccati_max_iterations", c.riccati_max_iterations);
  if (c.riccati_max_iterations < 1) r.fail("riccati_max_iterations", "must be >= 1");
  c.riccati_tolerance = r.positive("riccati_tolerance", c.riccati_tolerance);
  const std::string sat = r.choice("saturation", std::string("auto"), std::vector<std::string>{"auto", "on", "off"});
  c.saturation = sat == "on"    ? BaselineConfig::Saturation::kOn
                 : sat == "off" ? BaselineConfig::Saturation::kOff
                                : BaselineConfig::Saturation::kAuto;
  c.rate_weights = inputWeights(r, "rate_weights", {c.rate_weights[0], c.rate_weights[1]});
  r.rejectUnknown();
  return c;
}

LmiControllerConfig parseLmiControllerConfig(const YAML::Node& mpc, const std::string& file) {
  LmiControllerConfig c;
  YAML::Node section;
  if (mpc.IsDefined() && mpc.IsMap()) {
    if (mpc["horizon"]) {
      scv::common::ConfigReader top(mpc, file, "mpc");
      c.horizon = top.integer("horizon");
      if (c.horizon < 1) top.fail("horizon", "must be >= 1");
    }
    if (mpc["lmi"]) section = mpc["lmi"];  // a missing section means all defaults
  }
  scv::common::ConfigReader r(section, file, "mpc.lmi");
  const std::vector<double> q = r.numbers("q_weights", std::vector<double>{1.0, 0.01, 1.0, 0.001}, 4);
  for (double v : q)
    if (v <= 0.0) r.fail("q_weights", "weights must be > 0 (Qbar^{1/2} enters the LMIs)");
  const std::vector<double> rw = r.numbers("r_weights", std::vector<double>{1.0, 1.0}, 2);
  for (double v : rw)
    if (v <= 0.0) r.fail("r_weights", "weights must be > 0");
  c.q_weights = Eigen::Vector4d(q[0], q[1], q[2], q[3]);
  c.r_weights = Eigen::Vector2d(rw[0], rw[1]);
  c.lyapunov = r.choice("lyapunov", std::string("common"), {"common", "vertex"});
  c.max_horizon = r.integer("max_horizon", c.max_horizon);
  if (c.max_horizon < 1) r.fail("max_horizon", "must be >= 1");
  c.time_budget_ms = r.nonNegative("time_budget_ms", c.time_budget_ms);
  c.warm_start = r.boolean("warm_start", c.warm_start);
  c.gap_tolerance = r.positive("gap_tolerance", c.gap_tolerance);
  if (c.gap_tolerance >= 1e-2) r.fail("gap_tolerance", "must be < 1e-2");
  c.max_iterations = r.integer("max_iterations", c.max_iterations);
  if (c.max_iterations < 1) r.fail("max_iterations", "must be >= 1");
  const std::vector<double> e = r.numbers("sfc_design_error", std::vector<double>{-1.0, 0.0, 0.0, 0.0}, 4);
  c.sfc_design_error = Eigen::Vector4d(e[0], e[1], e[2], e[3]);
  if (c.sfc_design_error.norm() == 0.0) r.fail("sfc_design_error", "must not be zero (the design would be unbounded)");
  c.tie_break = r.choice("tie_break", c.tie_break, {"min-norm", "none"});
  c.tie_break_weight = r.positive("tie_break_weight", c.tie_break_weight);
  c.eq30_split = r.boolean("eq30_split", c.eq30_split);
  c.lanes = r.choice("lanes", c.lanes, {"auto", "portable", "off"});
  if (c.tie_break_weight > 1e-1) r.fail("tie_break_weight", "must be <= 1e-1 (the cost it adds grows with it)");
  c.constraints = r.choice("constraints", c.constraints, {"auto", "on", "off"});
  c.slack_weight = r.positive("slack_weight", c.slack_weight);
  if (c.slack_weight > 1e8) r.fail("slack_weight", "must be <= 1e8 (the IPM's conditioning)");
  c.rate_weights = inputWeights(r, "rate_weights", {0.1, 0.1});
  // "auto" (the default): 1 for the paper's unconstrained problem, kBoundedPolytopeScale with
  // actuator bounds in the LMIs (resolved by the controller, which knows the bounds).
  if (r.has("polytope_scale") &&
      !(section["polytope_scale"].IsScalar() && section["polytope_scale"].as<std::string>() == "auto")) {
    c.polytope_scale = r.positive("polytope_scale");
    if (c.polytope_scale > 1.0) r.fail("polytope_scale", "must be in (0, 1] (a sub-polytope of the model's) or auto");
  } else {
    if (r.has("polytope_scale")) r.skip("polytope_scale");
    c.polytope_scale = 0.0;
  }
  c.terminal = r.choice("terminal", c.terminal, {"online", "scaled"});
  const std::vector<double> te = r.numbers("terminal_design_error", std::vector<double>{-0.1, 0.0, 0.0, 0.0}, 4);
  c.terminal_design_error = Eigen::Vector4d(te[0], te[1], te[2], te[3]);
  if (c.terminal_design_error.norm() == 0.0)
    r.fail("terminal_design_error", "must not be zero (the design would be unbounded)");
  r.rejectUnknown();
  return c;
}

LmpcConfig parseLmpcConfig(const YAML::Node& mpc, const std::string& file) {
  LmpcConfig c;
  YAML::Node section;  // stays null when absent
  if (mpc.IsDefined() && mpc.IsMap() && mpc["lmpc"]) section = mpc["lmpc"];
  scv::common::ConfigReader r(section, file, "mpc.lmpc");
  c.horizon = r.integer("horizon", c.horizon);
  if (c.horizon < 1 || c.horizon > 200) r.fail("horizon", "must be in [1, 200]");
  c.q_weights = stateWeights(r, "q_weights", {10.0, 0.1, 10.0, 0.01});
  c.r_weights =
      inputWeights(r, "r_weights", {0.1, 0.1}, "weights must be > 0 (the QP's Hessian must be positive definite)");
  c.terminal_weight = r.choice("terminal_weight", c.terminal_weight, {"stage", "riccati"});
  c.design_vertex = r.integer("design_vertex", c.design_vertex);
  if (c.design_vertex < -1) r.fail("design_vertex", "must be -1 (the pi = 0 vertex) or a vertex index");
  c.time_budget_ms = r.nonNegative("time_budget_ms", c.time_budget_ms);
  c.warm_start = r.boolean("warm_start", c.warm_start);
  c.tolerance = r.inOpenInterval("tolerance", 0.0, 1e-2, c.tolerance);
  c.max_iterations = r.integer("max_iterations", c.max_iterations);
  if (c.max_iterations < 1) r.fail("max_iterations", "must be >= 1");
  r.rejectUnknown();
  return c;
}

NmpcConfig parseNmpcConfig(const YAML::Node& mpc, const std::string& file) {
  NmpcConfig c;
  YAML::Node section;  // stays null when absent
  if (mpc.IsDefined() && mpc.IsMap() && mpc["nmpc"]) section = mpc["nmpc"];
  scv::common::ConfigReader r(section, file, "mpc.nmpc");
  c.horizon = r.integer("horizon", c.horizon);
  if (c.horizon < 1 || c.horizon > 200) r.fail("horizon", "must be in [1, 200]");
  c.q_weights = stateWeights(r, "q_weights", {1.0, 0.01, 1.0, 0.001});
  c.r_weights = inputWeights(r, "r_weights", {0.01, 0.01},
                             "weights must be > 0 (the Gauss-Newton Hessian must be positive definite)");
  c.rate_weight = r.nonNegative("rate_weight", c.rate_weight);
  c.terminal_weight = r.choice("terminal_weight", c.terminal_weight, {"stage", "riccati"});
  c.substeps = r.integer("substeps", c.substeps);
  if (c.substeps < 1 || c.substeps > 64) r.fail("substeps", "must be in [1, 64]");
  c.contact_smoothing = r.nonNegative("contact_smoothing", c.contact_smoothing);
  c.hessian = r.choice("hessian", c.hessian, {"gauss-newton", "limited-memory"});
  c.tolerance = r.inOpenInterval("tolerance", 0.0, 1e-2, c.tolerance);
  c.acceptable_tolerance = r.inOpenInterval("acceptable_tolerance", 0.0, 1.0, c.acceptable_tolerance);
  if (c.acceptable_tolerance < c.tolerance) r.fail("acceptable_tolerance", "must be >= mpc.nmpc.tolerance");
  c.mu_strategy = r.choice("mu_strategy", c.mu_strategy, {"monotone", "adaptive"});
  c.max_iterations = r.integer("max_iterations", c.max_iterations);
  if (c.max_iterations < 1) r.fail("max_iterations", "must be >= 1");
  c.time_budget_ms = r.nonNegative("time_budget_ms", c.time_budget_ms);
  c.warm_start = r.boolean("warm_start", c.warm_start);
  c.timeout_reaction = r.choice("timeout_reaction", c.timeout_reaction, {"lmi", "iterate"});
  r.rejectUnknown();
  return c;
}

}  // namespace scv::control
