// scvbench simulate: the plant open loop, without DDS.
//   scvbench simulate --input U.csv --duration S --out X.csv [--dt S] [--config F] [--set key=value ...]
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>

#include "command.hpp"
#include "scv/common/config.hpp"
#include "scv/common/csv.hpp"
#include "scv/model/input_schedule.hpp"
#include "scv/model/plant.hpp"

namespace {

const char* kUsage =
    "usage: scvbench simulate --input U.csv --duration S --out X.csv [--dt S] [--config F] [--set key=value ...]\n"
    "  U.csv: header t,delta_f,delta_c (absolute deflections, rad), each row held from its t to the next;\n"
    "         the first row must be at t <= 0 and t must increase strictly.\n"
    "  X.csv: t,z,w,theta,q,F_plane_N,contact, one row per integrator step from t = 0\n"
    "         (contact: 1 bottom, -1 top, 0 inside the cavity).\n"
    "  --config: vehicle config (default: the repository's config/vehicle.yaml); --dt overrides integrator.dt.\n";

std::string defaultConfigPath() {
  // The repository's config, found next to the build tree (build/bin/../../config) or, failing that,
  // through the source directory compiled in.
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto cand = exe.parent_path().parent_path().parent_path() / "config" / "vehicle.yaml";
    if (std::filesystem::exists(cand)) return cand.string();
  }
#ifdef SCV_SOURCE_DIR
  return std::string(SCV_SOURCE_DIR) + "/config/vehicle.yaml";
#else
  return "config/vehicle.yaml";
#endif
}

int badInput(const std::string& msg) {
  std::cerr << "scvbench simulate: " << msg << "\n";
  return scv::cli::kExitBadInput;
}

int runSimulate(const std::vector<std::string>& args) {
  std::optional<std::string> input, out, config;
  std::optional<double> duration, dt;
  std::vector<std::string> overrides;
  const auto number = [](const std::string& flag, const std::string& v) {
    std::size_t pos = 0;
    double d = 0;
    try {
      d = std::stod(v, &pos);
    } catch (...) {
      pos = 0;
    }
    if (pos != v.size() || !std::isfinite(d) || !(d > 0))
      throw std::invalid_argument(flag + " needs a positive number, got '" + v + "'");
    return d;
  };
  try {
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      if (a == "--help" || a == "-h") {
        std::cout << kUsage;
        return scv::cli::kExitOk;
      }
      if (i + 1 >= args.size()) throw std::invalid_argument("missing value after " + a);
      const std::string& v = args[++i];
      if (a == "--input")
        input = v;
      else if (a == "--out")
        out = v;
      else if (a == "--config")
        config = v;
      else if (a == "--duration")
        duration = number(a, v);
      else if (a == "--dt")
        dt = number(a, v);
      else if (a == "--set")
        overrides.push_back(v);
      else
        throw std::invalid_argument("unknown option " + a);
    }
    if (!input || !out || !duration) throw std::invalid_argument("--input, --duration and --out are required");
  } catch (const std::invalid_argument& e) {
    std::cerr << kUsage;
    return badInput(e.what());
  }

  scv::model::VehicleParams params;
  scv::model::InputSchedule sched;
  try {
    if (dt) overrides.push_back("integrator.dt=" + scv::common::formatNumber(*dt));
    params = scv::model::loadVehicleParams(config.value_or(defaultConfigPath()), overrides);
    sched = scv::model::readInputSchedule(*input);
  } catch (const scv::common::ConfigError& e) {
    return badInput(e.what());
  } catch (const scv::common::CsvError& e) {
    return badInput(e.what());
  }

  scv::model::VehiclePlant plant(params);
  std::unique_ptr<scv::common::CsvWriter> w;
  try {
    w = std::make_unique<scv::common::CsvWriter>(
        *out, std::vector<std::string>{"t", "z", "w", "theta", "q", "F_plane_N", "contact"});
  } catch (const std::exception& e) {
    return badInput(e.what());
  }
  const auto row = [&] {
    const auto& x = plant.state();
    const auto& pl = plant.lastPlaning();
    w->writeRow({plant.time(), x(0), x(1), x(2), x(3), pl.force_N, static_cast<double>(static_cast<int>(pl.contact))});
  };
  const long steps = std::lround(*duration / plant.dt());
  std::size_t idx = sched.at(0.0, 0);
  row();
  for (long k = 0; k < steps; ++k) {
    // The input row in force over [t_k, t_k + dt): zero-order hold from each row's time.
    idx = sched.at(plant.time(), idx);
    plant.step(scv::model::Vec2(sched.df[idx], sched.dc[idx]));
    if (!plant.state().allFinite()) {
      w->flush();
      std::cerr << "scvbench simulate: state diverged (non-finite) at t = " << plant.time() << " s\n";
      return scv::cli::kExitFailed;
    }
    row();
  }
  w->flush();
  return scv::cli::kExitOk;
}

}  // namespace

SCV_REGISTER_COMMAND("simulate", "run the vehicle model open loop from an input CSV (no DDS)", &runSimulate);
