#include "base/json_number.h"

#include <limits>
#include <string>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

TEST(JsonNumberTest, NonFiniteDoublesAreNullAndFiniteOnesStayNumbers) {
  for (const double value :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
        -std::numeric_limits<double>::infinity()}) {
    const nlohmann::ordered_json json = JsonNumber(value);
    EXPECT_TRUE(json.is_null()) << value;
    EXPECT_EQ(DumpJson({{"rate", json}}), R"({"rate":null})") << value;
  }
  EXPECT_EQ(DumpJson({{"p50", JsonNumber(0.5)}, {"max", JsonNumber(-2.25)}}),
            R"({"p50":0.5,"max":-2.25})");
  EXPECT_TRUE(JsonNumber(3.0).is_number_float());
}

TEST(JsonNumberTest, StringsWithAQuoteANewlineOrBadUtf8AreEscaped) {
  const nlohmann::ordered_json json = {{"log", "say \"hi\"\nback\\slash"}, {"bad", "a\xff"}};
  EXPECT_EQ(DumpJson(json),
            "{\"log\":\"say \\\"hi\\\"\\nback\\\\slash\",\"bad\":\"a\xEF\xBF\xBD\"}");
  EXPECT_EQ(nlohmann::ordered_json::parse(DumpJson(json))["log"], "say \"hi\"\nback\\slash");
}

TEST(JsonNumberTest, KeysKeepTheirOrderAndIndentPrettyPrints) {
  nlohmann::ordered_json json;
  json["zeta"] = 1;
  json["alpha"] = 2;
  EXPECT_EQ(DumpJson(json), R"({"zeta":1,"alpha":2})");
  EXPECT_EQ(DumpJson(json, 2), "{\n  \"zeta\": 1,\n  \"alpha\": 2\n}");
}

}  // namespace
}  // namespace loopmap
