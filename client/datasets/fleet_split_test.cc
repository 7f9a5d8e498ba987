#include "client/datasets/fleet_split.h"

#include <cmath>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

TEST(FleetSplitTest, SessionsCoverTheRunInOrderEachLongEnough) {
  for (uint64_t seed : {1u, 2u, 3u, 99u}) {
    for (int sessions : {1, 2, 3, 5}) {
      FleetSplitOptions options;
      options.sessions = sessions;
      options.seed = seed;
      auto split = SplitIntoSessions(400, options);
      ASSERT_TRUE(split.ok()) << split.status();
      ASSERT_EQ(split->size(), static_cast<size_t>(sessions));
      EXPECT_EQ(split->front().begin, 0u);
      EXPECT_EQ(split->back().end, 400u);
      for (size_t k = 0; k < split->size(); ++k) {
        EXPECT_GE((*split)[k].end - (*split)[k].begin, 400u / sessions / 4) << k;
        if (k > 0) {
          EXPECT_EQ((*split)[k].begin, (*split)[k - 1].end);
        }
      }
    }
  }
}

TEST(FleetSplitTest, TheSeedChoosesTheCutsAndTheSameSeedTheSameOnes) {
  FleetSplitOptions a;
  a.seed = 1;
  FleetSplitOptions b;
  b.seed = 2;
  auto first = SplitIntoSessions(1000, a);
  auto again = SplitIntoSessions(1000, a);
  auto other = SplitIntoSessions(1000, b);
  ASSERT_TRUE(first.ok() && again.ok() && other.ok());
  for (size_t k = 0; k < first->size(); ++k) EXPECT_EQ((*first)[k].end, (*again)[k].end);
  EXPECT_NE((*first)[0].end, (*other)[0].end);
}

TEST(FleetSplitTest, BadOptionsNameTheField) {
  FleetSplitOptions none;
  none.sessions = 0;
  EXPECT_NE(SplitIntoSessions(100, none).status().message().find("sessions"), std::string::npos);
  FleetSplitOptions many;
  many.sessions = 3;
  many.min_keyframes = 50;
  auto short_run = SplitIntoSessions(120, many);
  EXPECT_EQ(short_run.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(short_run.status().message().find("120"), std::string::npos);
}

TEST(FleetSplitTest, ReZeroedOdometryStartsAtTheIdentityWithTheLogsMotions) {
  std::vector<Pose2> odometry;
  for (int k = 0; k < 10; ++k) odometry.push_back({3.0 + k, -1.0 + 0.5 * k, 0.1 * k});
  const std::vector<Pose2> session = ReZeroedOdometry(odometry, {4, 9});
  ASSERT_EQ(session.size(), 5u);
  EXPECT_NEAR(session[0].x, 0.0, 1e-12);
  EXPECT_NEAR(session[0].y, 0.0, 1e-12);
  EXPECT_NEAR(session[0].theta, 0.0, 1e-12);
  for (size_t k = 1; k < session.size(); ++k) {
    const Pose2 given = Compose(Inverse(odometry[3 + k]), odometry[4 + k]);
    const Pose2 re_zeroed = Compose(Inverse(session[k - 1]), session[k]);
    EXPECT_NEAR(given.x, re_zeroed.x, 1e-9);
    EXPECT_NEAR(given.y, re_zeroed.y, 1e-9);
    EXPECT_NEAR(given.theta, re_zeroed.theta, 1e-9);
  }
  EXPECT_TRUE(ReZeroedOdometry(odometry, {5, 11}).empty());
}

}  // namespace
}  // namespace loopmap
