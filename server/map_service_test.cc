// MapServiceImpl over an in-process channel: the real service, registry,
// sessions and SQLite store, without a port.
#include "server/map_service.h"

#include <thread>

#include "client/map_client.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "storage/sqlite/sqlite_map_store.h"

namespace loopmap {
namespace {

class MapServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto store = SqliteMapStore::Open(":memory:", {});
    ASSERT_TRUE(store.ok()) << store.status();
    store_ = *std::move(store);
    MapSessionOptions options;
    options.max_batch = 16;
    registry_ = std::make_unique<MapRegistry>(store_.get(), options, &clock_);
    service_ = std::make_unique<MapServiceImpl>(registry_.get(), MapServiceOptions{});
    grpc::ServerBuilder builder;
    builder.RegisterService(service_.get());
    server_ = builder.BuildAndStart();
    client_ = std::make_unique<MapClient>(server_->InProcessChannel({}));
  }

  void TearDown() override {
    server_->Shutdown();
    registry_->CloseAll();
  }

  StreamSummary Stream(const std::string& map, const std::string& robot, int count,
                       std::vector<v1::KeyframeResult>* acks) {
    int i = 0;
    return client_->StreamKeyframes(
        [&](v1::Keyframe* keyframe) {
          if (i >= count) return false;
          keyframe->set_map(map);
          keyframe->set_robot_id(robot);
          keyframe->set_seq(i + 1);
          keyframe->mutable_odometry()->set_x(0.5 * i);
          keyframe->set_raw_descriptor(std::string(64, static_cast<char>(i)));
          ++i;
          return true;
        },
        [&](const v1::KeyframeResult& ack) { acks->push_back(ack); });
  }

  SystemClock clock_;
  std::unique_ptr<SqliteMapStore> store_;
  std::unique_ptr<MapRegistry> registry_;
  std::unique_ptr<MapServiceImpl> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<MapClient> client_;
};

TEST_F(MapServiceTest, OneAckPerKeyframeInOrder) {
  ASSERT_TRUE(client_->CreateMap("a").ok());
  std::vector<v1::KeyframeResult> acks;
  const StreamSummary summary = Stream("a", "r1", 500, &acks);
  ASSERT_TRUE(summary.status.ok()) << summary.status;
  ASSERT_EQ(acks.size(), 500u);
  for (size_t i = 0; i < acks.size(); ++i) {
    EXPECT_EQ(acks[i].acked_seq(), static_cast<int64_t>(i + 1));
    EXPECT_EQ(acks[i].node_id(), static_cast<int64_t>(i));
  }
  EXPECT_EQ(summary.last_acked_seq, 500);
}

TEST_F(MapServiceTest, MapsProgressInParallelAndListMapsCountsThem) {
  ASSERT_TRUE(client_->CreateMap("a").ok());
  ASSERT_TRUE(client_->CreateMap("b").ok());
  std::vector<v1::KeyframeResult> acks_a, acks_b;
  std::thread other([&] { EXPECT_TRUE(Stream("b", "r2", 300, &acks_b).status.ok()); });
  EXPECT_TRUE(Stream("a", "r1", 200, &acks_a).status.ok());
  other.join();
  auto maps = client_->ListMaps();
  ASSERT_TRUE(maps.ok());
  ASSERT_EQ(maps->size(), 2u);
  for (const v1::MapInfo& map : *maps) {
    EXPECT_EQ(map.node_count(), map.name() == "a" ? 200 : 300) << map.name();
  }
}

TEST_F(MapServiceTest, GraphIsPagedAndReadableAtOldVersions) {
  ASSERT_TRUE(client_->CreateMap("a").ok());
  std::vector<v1::KeyframeResult> acks;
  ASSERT_TRUE(Stream("a", "r1", 250, &acks).status.ok());
  auto graph = client_->GetGraph("a", 0, /*page_size=*/7);
  ASSERT_TRUE(graph.ok()) << graph.status();
  ASSERT_EQ(graph->nodes.size(), 250u);
  EXPECT_EQ(graph->edges.size(), 249u);
  for (size_t i = 0; i < graph->nodes.size(); ++i) {
    EXPECT_EQ(graph->nodes[i].id(), static_cast<int64_t>(i));
    EXPECT_EQ(graph->nodes[i].seq(), static_cast<int64_t>(i + 1));
  }
  auto old = client_->GetGraph("a", acks[9].map_version(), 4);
  ASSERT_TRUE(old.ok()) << old.status();
  EXPECT_EQ(old->nodes.size(), 10u);
  EXPECT_EQ(old->version, acks[9].map_version());
  auto versions = client_->ListVersions("a");
  ASSERT_TRUE(versions.ok());
  EXPECT_EQ(versions->size(), 250u);
}

TEST_F(MapServiceTest, StreamToUnknownMapFailsWithNotFoundNamingTheMap) {
  std::vector<v1::KeyframeResult> acks;
  const StreamSummary summary = Stream("nope", "r1", 3, &acks);
  EXPECT_EQ(summary.status.code(), absl::StatusCode::kNotFound);
  EXPECT_NE(summary.status.message().find("nope"), std::string::npos) << summary.status;
  EXPECT_TRUE(acks.empty());
}

TEST_F(MapServiceTest, KeyframesAckedBeforeABadOneStayAcked) {
  ASSERT_TRUE(client_->CreateMap("a").ok());
  int i = 0;
  std::vector<v1::KeyframeResult> acks;
  const StreamSummary summary = client_->StreamKeyframes(
      [&](v1::Keyframe* keyframe) {
        if (i >= 5) return false;
        keyframe->set_map("a");
        keyframe->set_robot_id("r1");
        keyframe->set_seq(++i);
        keyframe->mutable_odometry()->set_x(i == 4 ? std::nan("") : i);
        return true;
      },
      [&](const v1::KeyframeResult& ack) { acks.push_back(ack); });
  EXPECT_EQ(summary.status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(summary.status.message().find("odometry.x"), std::string::npos) << summary.status;
  EXPECT_EQ(acks.size(), 3u);
  EXPECT_EQ(summary.last_acked_seq, 3);
  auto graph = client_->GetGraph("a");
  ASSERT_TRUE(graph.ok());
  EXPECT_EQ(graph->nodes.size(), 3u);
}

TEST_F(MapServiceTest, NavigationTargetIsAnsweredForARobotThatAsks) {
  ASSERT_TRUE(client_->CreateMap("a").ok());
  std::vector<v1::KeyframeResult> acks;
  ASSERT_TRUE(Stream("a", "r1", 30, &acks).status.ok());  // 14.5 m at 0.5 m per keyframe.
  auto navigation = client_->GetNavigationTarget("a", "r1");
  ASSERT_TRUE(navigation.ok()) << navigation.status();
  EXPECT_EQ(navigation->mode(), v1::NAVIGATION_MODE_LOOP_CLOSING);
  EXPECT_TRUE(navigation->has_target());
  EXPECT_EQ(navigation->target_node(), acks.back().navigation().target_node());
  EXPECT_EQ(client_->GetNavigationTarget("a", "r9").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->GetNavigationTarget("a", "").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client_->GetNavigationTarget("zz", "r1").status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace loopmap
