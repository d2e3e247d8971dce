// DumpJson (engine/io/json.cpp): how the engine's JSON output files are written.
#include "engine/io/json.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <limits>
#include <string>

namespace symscan {
namespace {

TEST(DumpJsonTest, NonFiniteNumbersAreWrittenAsNull) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  Json j = Json::object();
  j["nan"] = nan;
  j["inf"] = inf;
  j["minus_inf"] = -inf;
  j["float_nan"] = std::numeric_limits<float>::quiet_NaN();
  j["in_array"] = Json::array({1.5, nan});
  const std::string text = DumpJson(j, 0);
  EXPECT_EQ(text, R"({"nan":null,"inf":null,"minus_inf":null,"float_nan":null,"in_array":[1.5,null]})" "\n");
  EXPECT_TRUE(nlohmann::json::parse(text).at("nan").is_null());
}

TEST(DumpJsonTest, KeysKeepTheirInsertionOrder) {
  Json j = Json::object();
  j["zeta"] = 1;
  j["alpha"] = 2;
  j["mid"]["b"] = 3;
  j["mid"]["a"] = 4;
  j["zeta"] = 5;  // replacing a value keeps its place
  EXPECT_EQ(DumpJson(j, 0), R"({"zeta":5,"alpha":2,"mid":{"b":3,"a":4}})" "\n");
}

TEST(DumpJsonTest, CountsAreIntegersAndOtherNumbersReadBackExactly) {
  Json j = Json::object();
  j["count"] = std::size_t{3};
  j["signed"] = -1;
  j["whole_double"] = 3.0;
  j["third"] = 1.0 / 3.0;
  j["big"] = 500000.013;
  const std::string text = DumpJson(j, 0);
  EXPECT_NE(text.find(R"("count":3,"signed":-1,"whole_double":3.0)"), std::string::npos) << text;
  const nlohmann::json back = nlohmann::json::parse(text);
  EXPECT_EQ(back.at("third").get<double>(), 1.0 / 3.0);
  EXPECT_EQ(back.at("big").get<double>(), 500000.013);
}

TEST(DumpJsonTest, IndentsEachLevelAndEndsWithANewline) {
  Json j = Json::object();
  j["a"] = Json::array({1, 2});
  j["b"] = Json::object();
  EXPECT_EQ(DumpJson(j), "{\n  \"a\": [\n    1,\n    2\n  ],\n  \"b\": {}\n}\n");
  EXPECT_EQ(DumpJson(j, 1), "{\n \"a\": [\n  1,\n  2\n ],\n \"b\": {}\n}\n");
}

TEST(DumpJsonTest, StringsAreEscapedAndInvalidUtf8IsReplaced) {
  Json j = Json::object();
  j["path"] = std::string("scan\xff.ply");  // a Latin-1 file name
  j["text"] = std::string("a\"b\\c\nd\x01");
  EXPECT_EQ(DumpJson(j, 0), "{\"path\":\"scan\xEF\xBF\xBD.ply\",\"text\":\"a\\\"b\\\\c\\nd\\u0001\"}\n");
}

}  // namespace
}  // namespace symscan
