#pragma once
// Numeric CSV files: a writer with deterministic shortest round-trip formatting (a rerun with the
// same inputs produces a byte-identical file) and a strict reader.
#include <cstddef>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace scv::common {

// what() = "<file>:<line>: <reason>"  (line 1-based, 0 when not about a line, e.g. cannot open).
class CsvError : public std::runtime_error {
 public:
  CsvError(std::string file, int line, std::string reason);
  std::string file;
  int line;
  std::string reason;
};

// Shortest decimal text that parses back to exactly v (std::to_chars); "nan", "inf", "-inf" for
// non-finite values.
std::string formatNumber(double v);

class CsvWriter {
 public:
  // Creates/truncates path and writes the header. Throws std::runtime_error if it cannot, and
  // std::invalid_argument for an empty header or a column name that is empty or contains ',' / EOL.
  CsvWriter(const std::string& path, std::vector<std::string> header);
  // One row; its size must equal the header's (std::invalid_argument otherwise).
  void writeRow(const std::vector<double>& row);
  void flush();
  const std::vector<std::string>& header() const { return header_; }
  std::size_t rowsWritten() const { return rows_; }

 private:
  std::string path_;
  std::vector<std::string> header_;
  std::ofstream out_;
  std::size_t rows_ = 0;
  std::string buf_;
};

struct CsvTable {
  std::string file;
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;  // all cells finite
  std::vector<int> lines;                 // 1-based source line of each row
  // Index of a column; std::out_of_range if absent.
  std::size_t column(const std::string& name) const;
  bool hasColumn(const std::string& name) const;
  std::vector<double> columnValues(const std::string& name) const;
};

// The longest line readCsv accepts: a CSV line of the bench is under 1 KiB.
inline constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;

// Reads a CSV with a header line. Errors (CsvError, naming file and line): cannot open, empty file,
// empty or duplicate column name, missing required column, row with the wrong number of cells,
// non-numeric cell, NaN/Inf cell, a line longer than kMaxLineBytes. Blank lines are skipped; surrounding spaces and CR
// are ignored.
CsvTable readCsv(const std::string& path, const std::vector<std::string>& required_columns = {});

}  // namespace scv::common
