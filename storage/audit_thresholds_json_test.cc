#include "storage/audit_thresholds_json.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace loopmap {
namespace {

TEST(AuditThresholdsJsonTest, KeepsOrderAndTypeBothWays) {
  const std::vector<AuditThreshold> thresholds = {
      {"top_s", int64_t{10}}, {"min_score", 20.0}, {"gate_on_both_variances", true},
      {"max_selection_distance_m", 0.25}};
  const std::string json = EncodeThresholdsJson(thresholds);
  EXPECT_EQ(json,
            R"({"top_s":10,"min_score":20.0,"gate_on_both_variances":true,)"
            R"("max_selection_distance_m":0.25})");
  absl::StatusOr<std::vector<AuditThreshold>> decoded = DecodeThresholdsJson(json);
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  EXPECT_EQ(*decoded, thresholds);
}

TEST(AuditThresholdsJsonTest, NonFiniteDoublesAreStringsJsonCanCarry) {
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<AuditThreshold> thresholds = {
      {"max", inf}, {"min", -inf}, {"undefined", std::numeric_limits<double>::quiet_NaN()}};
  const std::string json = EncodeThresholdsJson(thresholds);
  EXPECT_EQ(json, R"({"max":"Infinity","min":"-Infinity","undefined":"NaN"})");
  absl::StatusOr<std::vector<AuditThreshold>> decoded = DecodeThresholdsJson(json);
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  ASSERT_EQ(decoded->size(), 3u);
  EXPECT_EQ(std::get<double>((*decoded)[0].value), inf);
  EXPECT_EQ(std::get<double>((*decoded)[1].value), -inf);
  EXPECT_TRUE(std::isnan(std::get<double>((*decoded)[2].value)));
}

TEST(AuditThresholdsJsonTest, NamesAreEscaped) {
  const std::string json = EncodeThresholdsJson({{"a \"quoted\"\nname", 1.5}});
  EXPECT_EQ(json, R"({"a \"quoted\"\nname":1.5})");
  absl::StatusOr<std::vector<AuditThreshold>> decoded = DecodeThresholdsJson(json);
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  EXPECT_EQ((*decoded)[0].name, "a \"quoted\"\nname");
}

TEST(AuditThresholdsJsonTest, ReadsWhatEarlierVersionsWrote) {
  // The Bayes audit's hand-written object, with a space after the colon.
  absl::StatusOr<std::vector<AuditThreshold>> decoded =
      DecodeThresholdsJson(R"({"accept_posterior": 0.800})");
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  ASSERT_EQ(decoded->size(), 1u);
  EXPECT_EQ((*decoded)[0].name, "accept_posterior");
  EXPECT_DOUBLE_EQ(std::get<double>((*decoded)[0].value), 0.8);
  EXPECT_TRUE(DecodeThresholdsJson("")->empty());
}

TEST(AuditThresholdsJsonTest, AnythingElseIsDataLossNamingTheThreshold) {
  EXPECT_EQ(DecodeThresholdsJson("[1,2]").status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(DecodeThresholdsJson("{\"a\":").status().code(), absl::StatusCode::kDataLoss);
  absl::Status status = DecodeThresholdsJson(R"({"top_k":"ten"})").status();
  EXPECT_EQ(status.code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(status.message().find("top_k"), std::string::npos) << status;
}

}  // namespace
}  // namespace loopmap
