#pragma once
// The open-loop input of `scvbench simulate`: a CSV with header t,delta_f,delta_c (absolute fin
// and cavitator deflections, rad), each row held from its t to the next.
#include <cstddef>
#include <string>
#include <vector>

namespace scv::model {

struct InputSchedule {
  std::vector<double> t, df, dc;
  // Index of the row in force at time s (the last row with t <= s), searching on from hint.
  std::size_t at(double s, std::size_t hint) const {
    while (hint + 1 < t.size() && t[hint + 1] <= s + 1e-12) ++hint;
    return hint;
  }
};

// Reads path: scv::common::readCsv's rules, plus at least one row, t strictly increasing and the
// first row at t <= 0 (the input at t = 0 is needed). Errors: scv::common::CsvError naming the
// file and line.
InputSchedule readInputSchedule(const std::string& path);

}  // namespace scv::model
