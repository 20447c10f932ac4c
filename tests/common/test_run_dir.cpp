// prepareRunDir: a new, empty or earlier run's directory is made ready; an earlier run's own files
// are removed (none is left stale), anything else of the user is kept or the directory refused.
#include <gtest/gtest.h>

#include "scv/common/config.hpp"
#include "scv/common/run_dir.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using scv::common::ConfigError;
using scv::common::prepareRunDir;

TEST(RunDir, CreatesAMissingDirectoryAndAcceptsAnEmptyOne) {
  const fs::path d = scv::test::scratchDir() / "a" / "b";
  prepareRunDir(d);
  EXPECT_TRUE(fs::is_directory(d));
  prepareRunDir(d);
  EXPECT_TRUE(fs::is_empty(d));
}

TEST(RunDir, AnEarlierRunLosesTheBenchsFilesOnly) {
  const fs::path d = scv::test::scratchDir();
  fs::create_directories(d / "logs");
  for (const char* f : {"scenario.resolved.yaml", "summary.json", "plant_truth.csv", "rt_plant.csv", "can.log",
                        "logs/mpc.log", "logs/mpc.restart1.log", "notes.txt", "logs/keep.txt"})
    scv::test::writeFile(d / f, "old\n");
  prepareRunDir(d);
  for (const char* f : {"scenario.resolved.yaml", "summary.json", "plant_truth.csv", "rt_plant.csv", "can.log",
                        "logs/mpc.log", "logs/mpc.restart1.log"})
    EXPECT_FALSE(fs::exists(d / f)) << f;
  EXPECT_TRUE(fs::exists(d / "notes.txt"));
  EXPECT_TRUE(fs::exists(d / "logs/keep.txt"));
}

TEST(RunDir, RefusesAForeignDirectoryAndAFile) {
  const fs::path d = scv::test::scratchDir();
  scv::test::writeFile(d / "thesis.tex", "mine\n");
  try {
    prepareRunDir(d);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file, d.string());
    EXPECT_NE(e.reason.find("not a run directory of the bench"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::exists(d / "thesis.tex"));
  EXPECT_THROW(prepareRunDir(d / "thesis.tex"), ConfigError);
}
