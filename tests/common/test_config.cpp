#include <gtest/gtest.h>

#include "scv/common/config.hpp"
#include "test_util.hpp"

using scv::common::applyOverride;
using scv::common::ConfigError;
using scv::common::ConfigReader;
using scv::common::loadYamlFile;

namespace {
// Runs f, expects a ConfigError and returns it.
template <class F>
ConfigError expectConfigError(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError thrown";
  return ConfigError("", "", -1, "");
}

YAML::Node parse(const std::string& text) { return YAML::Load(text); }
}  // namespace

TEST(ConfigError, WhatHasFileLineKeyReason) {
  ConfigError e("cfg.yaml", "vehicle.sigma", 7, "must be in (0, 1)");
  EXPECT_STREQ(e.what(), "cfg.yaml:7: key 'vehicle.sigma': must be in (0, 1)");
  EXPECT_EQ(e.file, "cfg.yaml");
  EXPECT_EQ(e.key, "vehicle.sigma");
  EXPECT_EQ(e.line, 7);
  EXPECT_EQ(e.reason, "must be in (0, 1)");
}

// Without a source line (a --set value, a default, a whole-file error) no ":0" line is named.
TEST(ConfigError, WhatOmitsAMissingLine) {
  EXPECT_STREQ(ConfigError("step.yaml", "control_period_s", 0, "must divide tau").what(),
               "step.yaml: key 'control_period_s': must divide tau");
  EXPECT_STREQ(ConfigError("gone.yaml", "", 0, "cannot open file").what(), "gone.yaml: cannot open file");
  EXPECT_STREQ(ConfigError("cfg.yaml", "", 3, "YAML syntax error: x").what(), "cfg.yaml:3: YAML syntax error: x");
}

TEST(LoadYamlFile, ReadsValidFile) {
  auto dir = scv::test::scratchDir();
  auto p = scv::test::writeFile(dir / "ok.yaml", "a:\n  b: 3\n");
  auto n = loadYamlFile(p);
  EXPECT_EQ(n["a"]["b"].as<int>(), 3);
}

TEST(LoadYamlFile, MissingFileIsConfigError) {
  auto e = expectConfigError([] { loadYamlFile("/nonexistent/dir/x.yaml"); });
  EXPECT_EQ(e.file, "/nonexistent/dir/x.yaml");
  EXPECT_EQ(e.line, 0);
  EXPECT_NE(e.reason.find("cannot open"), std::string::npos);
}

TEST(LoadYamlFile, SyntaxErrorReportsLine) {
  auto dir = scv::test::scratchDir();
  auto p = scv::test::writeFile(dir / "bad.yaml", "a: 1\nb: 2\nc: [1, 2\nd: 4\n");
  auto e = expectConfigError([&] { loadYamlFile(p); });
  EXPECT_EQ(e.file, p);
  EXPECT_GE(e.line, 3);  // the unterminated flow sequence opens on line 3; the parser notices at or after it
  EXPECT_NE(e.reason.find("syntax"), std::string::npos);
}

TEST(LoadYamlFile, DirectoryIsConfigErrorNamingIt) {
  auto dir = scv::test::scratchDir();
  auto e = expectConfigError([&] { loadYamlFile(dir.string()); });
  EXPECT_EQ(e.file, dir.string());
  EXPECT_NE(e.reason.find("not a regular file"), std::string::npos);
}

TEST(LoadYamlFile, DuplicateKeyNamesKeyLineAndFirstLine) {
  auto dir = scv::test::scratchDir();
  auto p = scv::test::writeFile(dir / "dup.yaml", "name: d\nduration_s: 0.1\nduration_s: 0.2\n");
  auto e = expectConfigError([&] { loadYamlFile(p); });
  EXPECT_EQ(e.key, "duration_s");
  EXPECT_EQ(e.line, 3);
  EXPECT_NE(e.reason.find("duplicate key (first at line 2)"), std::string::npos);
  auto nested = scv::test::writeFile(dir / "nested.yaml", "a:\n  - {x: 1, x: 2}\n");
  EXPECT_EQ(expectConfigError([&] { loadYamlFile(nested); }).key, "a[0].x");
}

TEST(ApplyOverride, SetsExistingAndCreatesMissingMaps) {
  auto root = parse("a:\n  b: 1\n  keep: 5\n");
  applyOverride(root, "a.b=2.5");
  applyOverride(root, "x.y.z=true");
  applyOverride(root, "list=[1, 2, 3]");
  applyOverride(root, "m={p: 1, q: two}");
  applyOverride(root, " a.s = hello ");
  EXPECT_DOUBLE_EQ(root["a"]["b"].as<double>(), 2.5);
  EXPECT_EQ(root["a"]["keep"].as<int>(), 5);
  EXPECT_TRUE(root["x"]["y"]["z"].as<bool>());
  ASSERT_TRUE(root["list"].IsSequence());
  EXPECT_EQ(root["list"].size(), 3u);
  EXPECT_EQ(root["m"]["q"].as<std::string>(), "two");
  EXPECT_EQ(root["a"]["s"].as<std::string>(), "hello");
}

TEST(ApplyOverride, OnEmptyDocumentCreatesRootMap) {
  YAML::Node root = YAML::Load("");
  applyOverride(root, "a.b=1");
  EXPECT_EQ(root["a"]["b"].as<int>(), 1);
}

TEST(ApplyOverride, OverriddenValuesHaveNoLine) {
  auto root = parse("a:\n  b: 1\n");
  applyOverride(root, "a.b=xyz");
  ConfigReader r(root, "f.yaml");
  auto e = expectConfigError([&] { r.child("a").number("b"); });
  EXPECT_EQ(e.line, 0);
  EXPECT_EQ(e.key, "a.b");
}

TEST(ApplyOverride, MalformedAssignmentsAreErrors) {
  auto root = parse("a:\n  b: 1\n");
  for (const std::string bad : {"a.b", "=1", "a..b=1", ".a=1", "a.=1", "a b=1", "a.b=", "a.b=[1, 2"}) {
    auto e = expectConfigError([&] { applyOverride(root, bad); });
    EXPECT_EQ(e.file, "--set") << bad;
  }
  // A path through a scalar.
  auto e = expectConfigError([&] { applyOverride(root, "a.b.c=1"); });
  EXPECT_NE(e.reason.find("'a.b' is not a map"), std::string::npos) << e.what();
  // Nothing was changed by the failed attempts.
  EXPECT_EQ(root["a"]["b"].as<int>(), 1);
}

TEST(ConfigReader, ReadsTypedValuesAndDefaults) {
  auto n = parse("x: 1.5\ny: 3\nflag: yes\nname: abc\nmode: fast\nlist: [1, 2.5]\nsub:\n  k: -2\n");
  ConfigReader r(n, "f.yaml");
  EXPECT_DOUBLE_EQ(r.number("x"), 1.5);
  EXPECT_DOUBLE_EQ(r.positive("x"), 1.5);
  EXPECT_EQ(r.integer("y"), 3);
  EXPECT_TRUE(r.boolean("flag"));
  EXPECT_EQ(r.string("name"), "abc");
  EXPECT_EQ(r.choice("mode", "slow", {"slow", "fast"}), "fast");
  EXPECT_EQ(r.numbers("list"), (std::vector<double>{1, 2.5}));
  auto sub = r.child("sub");
  EXPECT_DOUBLE_EQ(sub.number("k"), -2);
  // Absent keys take defaults.
  EXPECT_DOUBLE_EQ(r.number("absent", 7.0), 7.0);
  EXPECT_EQ(r.integer("absent_i", 4), 4);
  EXPECT_FALSE(r.boolean("absent_b", false));
  EXPECT_EQ(r.choice("absent_c", "slow", {"slow", "fast"}), "slow");
  EXPECT_DOUBLE_EQ(r.child("absent_sub").number("q", 9.0), 9.0);
  EXPECT_TRUE(r.has("x"));
  EXPECT_FALSE(r.has("absent"));
  EXPECT_NO_THROW(r.rejectUnknown());
}

TEST(ConfigReader, IllTypedValuesNameFileKeyLineAndType) {
  auto n = parse("a: 1\nsub:\n  x: abc\n  i: 1.5\n  b: maybe\n  m: {p: 1}\n  e:\n  inf: .inf\n  l: [1, x]\n");
  ConfigReader r(n, "cfg.yaml");
  auto sub = r.child("sub");
  auto e = expectConfigError([&] { sub.number("x"); });
  EXPECT_EQ(e.file, "cfg.yaml");
  EXPECT_EQ(e.key, "sub.x");
  EXPECT_EQ(e.line, 3);
  EXPECT_NE(e.reason.find("expected a number"), std::string::npos);
  EXPECT_STREQ(e.what(), "cfg.yaml:3: key 'sub.x': expected a number, got 'abc'");

  e = expectConfigError([&] { sub.integer("i"); });
  EXPECT_EQ(e.line, 4);
  EXPECT_NE(e.reason.find("expected an integer"), std::string::npos);

  e = expectConfigError([&] { sub.boolean("b"); });
  EXPECT_EQ(e.line, 5);
  EXPECT_NE(e.reason.find("expected a boolean"), std::string::npos);

  e = expectConfigError([&] { sub.number("m"); });
  EXPECT_EQ(e.line, 6);
  EXPECT_NE(e.reason.find("got a map"), std::string::npos);

  e = expectConfigError([&] { sub.number("e"); });
  EXPECT_EQ(e.key, "sub.e");
  EXPECT_NE(e.reason.find("empty value"), std::string::npos);

  e = expectConfigError([&] { sub.number("inf"); });
  EXPECT_EQ(e.line, 8);
  EXPECT_NE(e.reason.find("finite"), std::string::npos);

  e = expectConfigError([&] { sub.numbers("l"); });
  EXPECT_EQ(e.line, 9);
  EXPECT_NE(e.reason.find("element 1"), std::string::npos);

  e = expectConfigError([&] { sub.numbers("x"); });
  EXPECT_NE(e.reason.find("list of numbers"), std::string::npos);

  e = expectConfigError([&] { r.child("a"); });
  EXPECT_EQ(e.key, "a");
  EXPECT_NE(e.reason.find("expected a map"), std::string::npos);
}

TEST(ConfigReader, RangeChecks) {
  auto n = parse("zero: 0\nneg: -1\nsigma: 1.0\nok: 0.5\nmode: other\nl: [1, 2, 3]\n");
  ConfigReader r(n, "f.yaml");
  auto e = expectConfigError([&] { r.positive("zero"); });
  EXPECT_EQ(e.line, 1);
  EXPECT_NE(e.reason.find("> 0"), std::string::npos);
  EXPECT_DOUBLE_EQ(r.nonNegative("zero"), 0.0);
  e = expectConfigError([&] { r.nonNegative("neg"); });
  EXPECT_NE(e.reason.find(">= 0"), std::string::npos);
  e = expectConfigError([&] { r.inOpenInterval("sigma", 0.0, 1.0); });
  EXPECT_EQ(e.key, "sigma");
  EXPECT_NE(e.reason.find("(0, 1)"), std::string::npos);
  EXPECT_DOUBLE_EQ(r.inOpenInterval("ok", 0.0, 1.0), 0.5);
  e = expectConfigError([&] { r.choice("mode", "a", {"a", "b"}); });
  EXPECT_NE(e.reason.find("one of: a, b"), std::string::npos);
  EXPECT_NE(e.reason.find("'other'"), std::string::npos);
  e = expectConfigError([&] { r.numbers("l", std::nullopt, 2); });
  EXPECT_NE(e.reason.find("expected 2 numbers, got 3"), std::string::npos);
  // Defaults are validated too: a bad default is a programming error reported the same way.
  e = expectConfigError([&] { r.positive("absent", -1.0); });
  EXPECT_EQ(e.key, "absent");
}

TEST(ConfigReader, MissingRequiredKeys) {
  auto n = parse("sub: {}\n");
  ConfigReader r(n, "f.yaml", "root");
  for (auto f : std::vector<std::function<void()>>{
           [&] { r.number("a"); }, [&] { r.integer("a"); }, [&] { r.boolean("a"); }, [&] { r.string("a"); },
           [&] { r.choice("a", std::nullopt, {"x"}); }, [&] { r.numbers("a"); }}) {
    auto e = expectConfigError(f);
    EXPECT_EQ(e.key, "root.a");
    EXPECT_EQ(e.line, 0);
    EXPECT_NE(e.reason.find("missing required key"), std::string::npos);
  }
}

TEST(ConfigReader, RejectUnknownReportsKeyAndLine) {
  auto n = parse("known: 1\nsub:\n  a: 1\n  typo: 2\n");
  ConfigReader r(n, "cfg.yaml");
  r.number("known");
  auto sub = r.child("sub");
  sub.number("a");
  auto e = expectConfigError([&] { r.rejectUnknown(); });
  EXPECT_EQ(e.key, "sub.typo");
  EXPECT_EQ(e.line, 4);
  EXPECT_EQ(e.reason, "unknown key");
  EXPECT_STREQ(e.what(), "cfg.yaml:4: key 'sub.typo': unknown key");
}

TEST(ConfigReader, RejectUnknownTopLevelAndSkip) {
  auto n = parse("a: 1\nb: 2\nother_section: {x: 1}\n");
  ConfigReader r(n, "cfg.yaml");
  r.number("a");
  r.skip("other_section");
  auto e = expectConfigError([&] { r.rejectUnknown(); });
  EXPECT_EQ(e.key, "b");
  EXPECT_EQ(e.line, 2);
  r.number("b");
  EXPECT_NO_THROW(r.rejectUnknown());
}

TEST(ConfigReader, HasAndLookupsDoNotInventKeys) {
  // yaml-cpp's non-const operator[] can insert placeholders; the reader must not.
  auto n = parse("a: 1\n");
  ConfigReader r(n, "cfg.yaml");
  EXPECT_FALSE(r.has("b"));
  r.number("b", 1.0);
  r.number("a");
  EXPECT_NO_THROW(r.rejectUnknown());
  EXPECT_EQ(n.size(), 1u);
}

TEST(ConfigReader, NonMapRootIsError) {
  auto n = parse("[1, 2]\n");
  auto e = expectConfigError([&] { ConfigReader r(n, "cfg.yaml", "vehicle"); });
  EXPECT_EQ(e.key, "vehicle");
  EXPECT_NE(e.reason.find("expected a map"), std::string::npos);
  EXPECT_NO_THROW(ConfigReader(YAML::Load(""), "empty.yaml"));
}

TEST(ConfigReader, FailNamesKeyAndLine) {
  auto n = parse("geo:\n  R: 0.1\n  Rc: 0.05\n");
  ConfigReader r(n, "cfg.yaml");
  auto g = r.child("geo");
  auto e = expectConfigError([&] { g.fail("Rc", "must be > R"); });
  EXPECT_STREQ(e.what(), "cfg.yaml:3: key 'geo.Rc': must be > R");
}
