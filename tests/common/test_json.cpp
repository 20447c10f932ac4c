#include <gtest/gtest.h>

#include <cmath>

#include "scv/common/json.hpp"
#include "test_util.hpp"

using scv::common::Json;

TEST(Json, ObjectKeepsInsertionOrderAndReplacesInPlace) {
  Json j = Json::object();
  j["zeta"] = 1;
  j["alpha"] = "a";
  j.set("mid", true);
  j["zeta"] = 2;  // replaced, position kept
  EXPECT_EQ(j.dump(0), R"({"zeta":2,"alpha":"a","mid":true})");
  EXPECT_EQ(j.size(), 3u);
}

TEST(Json, PrettyPrintNestedAndEmpty) {
  Json j;
  j["name"] = "run";
  j["values"].push(1.5).push(Json()).push(Json::array());
  j["empty"] = Json::object();
  EXPECT_EQ(j.dump(2),
            "{\n"
            "  \"name\": \"run\",\n"
            "  \"values\": [\n"
            "    1.5,\n"
            "    null,\n"
            "    []\n"
            "  ],\n"
            "  \"empty\": {}\n"
            "}");
}

TEST(Json, NumbersFiniteOrNullRoundTrip) {
  Json a = Json::array();
  a.push(std::nan("")).push(INFINITY).push(-INFINITY).push(0.1).push(1.0 / 3.0).push(-7).push(1e300);
  EXPECT_EQ(a.dump(0), "[null,null,null,0.1,0.3333333333333333,-7,1e+300]");
}

TEST(Json, StringsEscaped) {
  Json j = std::string(
      "q\"b\\s/n\nt\tc\x01\x1f"
      "\xc3\xa9");
  EXPECT_EQ(j.dump(0), "\"q\\\"b\\\\s/n\\nt\\tc\\u0001\\u001f\xc3\xa9\"");
  Json o;
  o["k\"ey"] = "\r\b\f";
  EXPECT_EQ(o.dump(0), "{\"k\\\"ey\":\"\\r\\b\\f\"}");
}

TEST(Json, TypeMisuseThrows) {
  Json s = "x";
  EXPECT_THROW(s["k"], std::logic_error);
  EXPECT_THROW(s.push(1), std::logic_error);
  Json o = Json::object();
  EXPECT_THROW(o.push(1), std::logic_error);
  Json a = Json::array();
  EXPECT_THROW(a["k"], std::logic_error);
}

TEST(Json, WriteFile) {
  auto dir = scv::test::scratchDir();
  Json j;
  j["a"] = 1;
  const auto p = (dir / "s.json").string();
  scv::common::writeJsonFile(p, j);
  EXPECT_EQ(scv::test::readFile(p), "{\n  \"a\": 1\n}\n");
  EXPECT_THROW(scv::common::writeJsonFile("/nonexistent/dir/s.json", j), std::runtime_error);
}
