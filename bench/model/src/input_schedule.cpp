#include "scv/model/input_schedule.hpp"

#include "scv/common/csv.hpp"

namespace scv::model {

InputSchedule readInputSchedule(const std::string& path) {
  const auto table = scv::common::readCsv(path, {"t", "delta_f", "delta_c"});
  if (table.rows.empty()) throw scv::common::CsvError(path, 2, "no input rows");
  InputSchedule s;
  const auto ct = table.column("t"), cf = table.column("delta_f"), cc = table.column("delta_c");
  for (std::size_t i = 0; i < table.rows.size(); ++i) {
    const double t = table.rows[i][ct];
    if (i > 0 && !(t > s.t.back()))
      throw scv::common::CsvError(path, table.lines[i],
                                  "time not increasing (t = " + scv::common::formatNumber(t) + " after " +
                                      scv::common::formatNumber(s.t.back()) + ")");
    s.t.push_back(t);
    s.df.push_back(table.rows[i][cf]);
    s.dc.push_back(table.rows[i][cc]);
  }
  if (s.t.front() > 0)
    throw scv::common::CsvError(path, table.lines[0], "the first row must be at t <= 0 (the input at t = 0 is needed)");
  return s;
}

}  // namespace scv::model
