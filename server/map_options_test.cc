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

TEST(MapOptionsTest, ProposedLoopsPerKeyframeRoundTripsAndIsBounded) {
  v1::MapOptions options;
  options.set_framework(v1::LOOP_FRAMEWORK_RANK_BASED);
  options.set_proposed_loops_per_keyframe(5);
  absl::StatusOr<std::string> text = MapOptionsText(options);
  ASSERT_TRUE(text.ok()) << text.status();
  EXPECT_EQ(*text, "framework=rank_based;proposed_loops_per_keyframe=5");
  absl::StatusOr<EngineOptions> engine = ApplyMapOptions(EngineOptions{}, *text);
  ASSERT_TRUE(engine.ok()) << engine.status();
  EXPECT_EQ(engine->proposed_loops.max_accepted_per_keyframe, 5);
  EXPECT_EQ(ApplyMapOptions(EngineOptions{}, "")->proposed_loops.max_accepted_per_keyframe, 1);
  options.set_proposed_loops_per_keyframe(100000);
  text = MapOptionsText(options);
  EXPECT_EQ(text.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(text.status().message().find("options.proposed_loops_per_keyframe"), std::string::npos);
  EXPECT_EQ(ApplyMapOptions(EngineOptions{}, "proposed_loops_per_keyframe=0").status().code(),
            absl::StatusCode::kDataLoss);
}

TEST(MapOptionsTest, StoredOptionsFromANewerServerAreDataLoss) {
  absl::StatusOr<EngineOptions> engine = ApplyMapOptions(EngineOptions{}, "framework=fancy");
  EXPECT_EQ(engine.status().code(), absl::StatusCode::kDataLoss);
}

}  // namespace
}  // namespace loopmap
