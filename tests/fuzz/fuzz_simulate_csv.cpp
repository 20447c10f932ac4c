// The input CSV of `scvbench simulate --input U.csv` (readInputSchedule). Documented error:
// scv::common::CsvError. What is accepted must be a schedule the simulation can hold: finite values,
// t strictly increasing from t <= 0.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "scv/common/csv.hpp"
#include "scv/model/input_schedule.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const scv::fuzz::Input raw = scv::fuzz::input(data, size);
  static scv::fuzz::ScratchFile file(".csv");
  const std::string& path = file.write(raw.bytes);
  scv::model::InputSchedule s;
  try {
    s = scv::model::readInputSchedule(path);
  } catch (const scv::common::CsvError&) {
    return 0;
  }
  scv::fuzz::accepted(raw);
  if (s.t.empty() || s.t.size() != s.df.size() || s.t.size() != s.dc.size()) scv::fuzz::broken("ragged schedule");
  if (!(s.t.front() <= 0)) scv::fuzz::broken("first row after t = 0");
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    if (!std::isfinite(s.t[i]) || !std::isfinite(s.df[i]) || !std::isfinite(s.dc[i]))
      scv::fuzz::broken("non-finite value accepted");
    if (i > 0 && !(s.t[i] > s.t[i - 1])) scv::fuzz::broken("time not increasing accepted");
  }
  return 0;
}
