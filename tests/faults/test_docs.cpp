// docs/faults.md must describe every registered kind with its parameters and defaults, and every
// YAML and `scvbench inject` example in it must be accepted by the parser it documents.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "scv/faults/fault_cli.hpp"
#include "scv/faults/fault_schedule.hpp"

using namespace scv::faults;

namespace {
std::string readDocs() {
  std::ifstream in(std::string(SCV_SOURCE_DIR) + "/docs/faults.md");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}
std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(' ');
  return a == std::string::npos ? "" : s.substr(a);
}
}  // namespace

TEST(FaultDocs, DescribeEveryKindWithTargetsParametersUnitsAndDefaults) {
  const std::string doc = readDocs();
  ASSERT_FALSE(doc.empty());
  for (const auto& k : faultKinds()) {
    const auto at = doc.find("#### `" + k.name + "`");
    ASSERT_NE(at, std::string::npos) << k.name;
    const auto end = doc.find("#### ", at + 5);
    const std::string section = doc.substr(at, end == std::string::npos ? std::string::npos : end - at);
    for (const auto& t : k.targets) EXPECT_NE(section.find("`" + t + "`"), std::string::npos) << k.name << " " << t;
    for (const auto& p : k.params) {
      const std::string row = "| `" + p.name + "` | " + p.unit + " | " +
                              (p.default_value ? fmt(*p.default_value) : std::string("(none)")) + " |";
      EXPECT_NE(section.find(row), std::string::npos) << k.name << ": " << row;
    }
    EXPECT_NE(section.find("**Detected by:**"), std::string::npos) << k.name;
    EXPECT_NE(section.find("scvbench inject " + k.name), std::string::npos) << k.name;
    EXPECT_NE(section.find("- {kind: " + k.name), std::string::npos) << k.name;
  }
}

TEST(FaultDocs, EveryYamlAndInjectExampleIsAccepted) {
  std::istringstream in(readDocs());
  std::string line;
  int yaml = 0, inject = 0;
  while (std::getline(in, line)) {
    const std::string l = trim(line);
    if (l.rfind("- {", 0) == 0 && l.find("kind:") != std::string::npos) {
      ++yaml;
      EXPECT_NO_THROW(parseFaults(YAML::Load("faults:\n  " + l)["faults"], "docs/faults.md")) << l;
    }
    const std::string cmd = "build/bin/scvbench inject ";
    if (l.rfind(cmd, 0) == 0 && l.find("KIND") == std::string::npos && l.find("--help") == std::string::npos) {
      ++inject;
      std::istringstream words(l.substr(cmd.size()));
      std::vector<std::string> args;
      for (std::string w; words >> w;) {
        if (w[0] == '#') break;
        args.push_back(w);
      }
      EXPECT_NO_THROW(parseInjectArgs(args, "live-1")) << l;
    }
  }
  EXPECT_GE(yaml, static_cast<int>(faultKinds().size()));
  EXPECT_GE(inject, static_cast<int>(faultKinds().size()));
}
