#pragma once
// The run directory of `scvbench run`, `up` and `closed-loop` (--out DIR): a new or empty
// directory, or the directory of an earlier run of the bench, which is reused without its files.
#include <filesystem>

namespace scv::common {

// Makes `dir` ready for a run:
//  - absent: created (with its parents);
//  - empty: used as it is;
//  - an earlier run's directory (it holds scenario.resolved.yaml or summary.json, which every run
//    writes): the bench's own files are removed first, so that none of them is left over from the
//    earlier run (top-level *.csv, can.log, summary.json, scenario.resolved.yaml and logs/*.log);
//    any other file is kept;
//  - anything else (a non-empty directory of something else, a file): refused.
// Throws ConfigError (file = dir) when refused or on an I/O error.
void prepareRunDir(const std::filesystem::path& dir);

}  // namespace scv::common
