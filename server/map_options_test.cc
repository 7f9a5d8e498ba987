#include "server/map_options.h"

#include "gtest/gtest.h"

namespace loopmap {
namespace {

TEST(MapOptionsTest, TheFrameworkRoundTripsThroughTheStoredText) {
  v1::MapOptions options;
  options.set_framework(v1::LOOP_FRAMEWORK_BAYES);
  absl::StatusOr<std::string> text = MapOptionsText(options);
  ASSERT_TRUE(text.ok());
  EXPECT_EQ(*text, "framework=bayes");
  absl::StatusOr<EngineOptions> engine = ApplyMapOptions(EngineOptions{}, *text);
  ASSERT_TRUE(engine.ok()) << engine.status();
  EXPECT_EQ(engine->framework, LoopFramework::kBayes);
  // No options: the server's defaults.
  engine = ApplyMapOptions(EngineOptions{}, "");
  ASSERT_TRUE(engine.ok());
  EXPECT_EQ(engine->framework, LoopFramework::kRankBased);
}

TEST(MapOptionsTest, AnUnknownFrameworkInARequestNamesTheField) {
  v1::MapOptions options;
  options.set_framework(static_cast<v1::LoopFramework>(7));
  absl::StatusOr<std::string> text = MapOptionsText(options);
  EXPECT_EQ(text.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(text.status().message().find("options.framework"), std::string::npos);
}

TEST(MapOptionsTest, StoredOptionsFromANewerServerAreDataLoss) {
  absl::StatusOr<EngineOptions> engine = ApplyMapOptions(EngineOptions{}, "framework=fancy");
  EXPECT_EQ(engine.status().code(), absl::StatusCode::kDataLoss);
}

}  // namespace
}  // namespace loopmap
