#pragma once
// The run directory of `scvbench run`, `up` and `closed-loop` (--out DIR): a new or empty
// directory, or the directory of an earlier run of the bench, which is reused without its files.
#include <cstddef>
#include <filesystem>

namespace scv::common {

// Makes `dir` ready for a run:
//  - absent: created (with its parents);
//  - empty: used as it is;
//  - an earlier run's directory (it holds scenario.resolved.yaml or summary.json, which every run
//    writes): the bench's own files are removed first, so that none of them is left over from the
//    earlier run (top-level *.csv, can.log, summary.json, scenario.resolved.yaml, .summary-reserve
//    and logs/*.log);
//    any other file is kept;
//  - anything else (a non-empty directory of something else, a file): refused.
// Throws ConfigError (file = dir) when refused or on an I/O error.
void prepareRunDir(const std::filesystem::path& dir);

// Disk space held for a run's summary.json, so that a run whose recordings fill the disk can still
// write its verdict: a file of `bytes` (`.summary-reserve`, a bench file prepareRunDir removes)
// allocated when the run starts, removed by release() (or the destructor) just before the summary
// is written. Without the space at the start there is no reserve (reserved() false); that is not an
// error of its own: the run finds out when it records.
class SummaryReserve {
 public:
  static constexpr const char* kFile = ".summary-reserve";
  static constexpr std::size_t kBytes = 64 * 1024;  // a summary.json is ~5 KiB
  explicit SummaryReserve(const std::filesystem::path& dir, std::size_t bytes = kBytes);
  ~SummaryReserve();
  SummaryReserve(const SummaryReserve&) = delete;
  SummaryReserve& operator=(const SummaryReserve&) = delete;
  bool reserved() const { return reserved_; }
  void release();

 private:
  std::filesystem::path path_;
  bool reserved_ = false;
};

}  // namespace scv::common
