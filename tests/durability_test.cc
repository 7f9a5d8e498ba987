// Durability of acks across crashes and stops of the real loopmapd: an ack
// means the keyframe survives `kill -9` (DESIGN.md section 4), a SIGTERM
// finishes in-flight commits and closes the database, and a robot that
// re-sends after a crash gets the same acks back without anything stored
// twice.
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/map_client.h"
#include "gtest/gtest.h"
#include "tests/testing/keyframe_factory.h"
#include "tests/testing/loopmapd_process.h"
#include "tests/testing/paced_stream.h"
#include "tests/testing/sqlite_probe.h"
#include "tests/testing/temp_dir.h"

namespace loopmap {
namespace {

using ::loopmap::testing::KeyframeFactory;
using ::loopmap::testing::KeyframeFactoryOptions;
using ::loopmap::testing::LoopmapdOptions;
using ::loopmap::testing::LoopmapdProcess;
using ::loopmap::testing::PacedStreamControl;
using ::loopmap::testing::StreamPaced;
using ::loopmap::testing::TempDir;

constexpr int64_t kKeyframes = 400;  // Ten laps; every 10th keyframe a PNG panorama.
constexpr int kWindow = 64;          // Unacked keyframes in flight.
constexpr std::chrono::seconds kExitTimeout(30);

std::string MapCondition(const std::string& map) {
  return absl::StrCat("map_id = (SELECT map_id FROM maps WHERE name = '", map, "')");
}

class DurabilityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    LoopmapdOptions options;
    options.db = dir_ / "loopmap.db";
    db_ = options.db;
    absl::StatusOr<std::unique_ptr<LoopmapdProcess>> server = LoopmapdProcess::Start(options);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
  }

  std::unique_ptr<MapClient> Client() const {
    return std::make_unique<MapClient>(server_->NewChannel());
  }

  KeyframeFactory Factory(const std::string& map) const {
    KeyframeFactoryOptions options;
    options.map = map;
    return KeyframeFactory(options);
  }

  // Streams every keyframe of `map` in one uninterrupted stream.
  std::vector<v1::KeyframeResult> StreamAll(const std::string& map) {
    std::vector<v1::KeyframeResult> acks;
    PacedStreamControl control;
    StreamSummary summary = StreamPaced(
        *Client(), Factory(map), 0, kKeyframes, kWindow,
        [&](const v1::KeyframeResult& ack) { acks.push_back(ack); }, &control);
    EXPECT_TRUE(summary.status.ok()) << summary.status;
    EXPECT_EQ(acks.size(), static_cast<size_t>(kKeyframes));
    return acks;
  }

  // Node count of `map` in the database file, by robot and seq.
  int64_t DuplicateNodeRows(const std::string& map) {
    absl::StatusOr<int64_t> n = testing::QueryInt64(
        db_, absl::StrCat("SELECT COUNT(*) FROM (SELECT 1 FROM nodes WHERE ", MapCondition(map),
                          " GROUP BY robot_id, seq HAVING COUNT(*) > 1)"));
    EXPECT_TRUE(n.ok()) << n.status();
    return n.value_or(-1);
  }

  int64_t JournalRows(const std::string& map) {
    absl::StatusOr<int64_t> n = testing::QueryInt64(
        db_, absl::StrCat("SELECT COUNT(*) FROM journal WHERE ", MapCondition(map)));
    EXPECT_TRUE(n.ok()) << n.status();
    return n.value_or(-1);
  }

  void ExpectIntegrityOk() {
    absl::StatusOr<std::string> integrity = testing::IntegrityCheck(db_);
    ASSERT_TRUE(integrity.ok()) << integrity.status();
    EXPECT_EQ(*integrity, "ok");
  }

  TempDir dir_{"loopmap-durability"};
  std::filesystem::path db_;
  std::unique_ptr<LoopmapdProcess> server_;
};

// Each round kills the server after a different number of acks, restarts it
// on the same file and checks the acks against the graph, then re-sends the
// whole sequence: acked keyframes come back as the same duplicate acks, the
// rest are processed, nothing is stored twice, and the resulting graph is the
// one an uninterrupted stream builds.
TEST_F(DurabilityTest, SigkillMidStreamLosesNoAckedKeyframeAndResendIsIdempotent) {
  ASSERT_TRUE(Client()->CreateMap("reference").ok());
  StreamAll("reference");
  absl::StatusOr<FullGraph> reference = Client()->GetGraph("reference");
  ASSERT_TRUE(reference.ok()) << reference.status();
  ASSERT_EQ(reference->nodes.size(), static_cast<size_t>(kKeyframes));
  std::map<int64_t, v1::GraphNode> reference_by_seq;
  for (const v1::GraphNode& node : reference->nodes) reference_by_seq[node.seq()] = node;
  const auto loop_edges =
      std::count_if(reference->edges.begin(), reference->edges.end(),
                    [](const v1::GraphEdge& edge) { return edge.kind() == v1::EDGE_KIND_LOOP; });
  std::printf("[ reference ] %zu nodes, %zu edges (%lld loop), head version %lld\n",
              reference->nodes.size(), reference->edges.size(), static_cast<long long>(loop_edges),
              static_cast<long long>(reference->version));

  const int kill_after_acks[] = {37, 161, 333};
  for (int round = 0; round < 3; ++round) {
    const std::string map = absl::StrCat("round-", round);
    const int kill_after = kill_after_acks[round];
    SCOPED_TRACE(absl::StrCat("map ", map, ", SIGKILL after ", kill_after, " acks"));
    ASSERT_TRUE(Client()->CreateMap(map).ok());
    const KeyframeFactory factory = Factory(map);

    // 1. Stream; SIGKILL the server the moment the N-th ack arrives. Acks the
    // client had already buffered still arrive afterwards and count too.
    std::map<int64_t, v1::KeyframeResult> acked;
    PacedStreamControl control;
    const StreamSummary summary = StreamPaced(
        *Client(), factory, 0, kKeyframes, kWindow,
        [&](const v1::KeyframeResult& ack) {
          EXPECT_FALSE(ack.duplicate());
          EXPECT_TRUE(acked.emplace(ack.acked_seq(), ack).second) << "seq " << ack.acked_seq();
          if (static_cast<int>(acked.size()) == kill_after) {
            EXPECT_TRUE(server_->Kill().ok());
            control.stop = true;
          }
        },
        &control);
    EXPECT_FALSE(summary.status.ok()) << "the stream should end with the server's death";
    ASSERT_GE(acked.size(), static_cast<size_t>(kill_after));
    ASSERT_LT(acked.size(), static_cast<size_t>(kKeyframes)) << "the kill was not mid-stream";
    // Acks are in order, so the acked seqs are exactly 0..K.
    EXPECT_EQ(acked.rbegin()->first, static_cast<int64_t>(acked.size()) - 1);
    std::printf("[ round %d ] killed after %d acks; %zu acks received in all, %lld sent\n", round,
                kill_after, acked.size(), static_cast<long long>(summary.sent));

    // 2. The file a crashed server left is sound.
    ExpectIntegrityOk();
    EXPECT_EQ(DuplicateNodeRows(map), 0);

    // 3. After a restart on the same file, every acked keyframe is a node.
    ASSERT_TRUE(server_->Restart().ok());
    absl::StatusOr<FullGraph> after_crash = Client()->GetGraph(map);
    ASSERT_TRUE(after_crash.ok()) << after_crash.status();
    std::map<int64_t, v1::GraphNode> node_by_seq;
    for (const v1::GraphNode& node : after_crash->nodes) {
      EXPECT_TRUE(node_by_seq.emplace(node.seq(), node).second) << "seq stored twice";
    }
    for (const auto& [seq, ack] : acked) {
      auto it = node_by_seq.find(seq);
      ASSERT_NE(it, node_by_seq.end()) << "acked seq " << seq << " lost by SIGKILL";
      EXPECT_EQ(it->second.id(), ack.node_id()) << "seq " << seq;
    }
    const size_t stored_before_resend = after_crash->nodes.size();
    EXPECT_GE(stored_before_resend, acked.size());

    // 4. The robot re-sends everything: the same acks for what was acked.
    int64_t duplicates_unseen = 0, fresh = 0;
    PacedStreamControl resend_control;
    const StreamSummary resend = StreamPaced(
        *Client(), factory, 0, kKeyframes, kWindow,
        [&](const v1::KeyframeResult& ack) {
          auto it = acked.find(ack.acked_seq());
          if (it != acked.end()) {
            const v1::KeyframeResult& first = it->second;
            EXPECT_TRUE(ack.duplicate()) << "seq " << ack.acked_seq();
            EXPECT_EQ(ack.node_id(), first.node_id()) << "seq " << ack.acked_seq();
            EXPECT_EQ(ack.map_version(), first.map_version()) << "seq " << ack.acked_seq();
            EXPECT_EQ(ack.pose().x(), first.pose().x()) << "seq " << ack.acked_seq();
            EXPECT_EQ(ack.pose().y(), first.pose().y()) << "seq " << ack.acked_seq();
            EXPECT_EQ(ack.pose().theta(), first.pose().theta()) << "seq " << ack.acked_seq();
            EXPECT_EQ(ack.variance(), first.variance()) << "seq " << ack.acked_seq();
            EXPECT_EQ(ack.loop_outcome(), first.loop_outcome()) << "seq " << ack.acked_seq();
          } else if (ack.duplicate()) {
            // Committed before the kill, but its ack never reached us.
            ++duplicates_unseen;
            EXPECT_LT(ack.acked_seq(), static_cast<int64_t>(stored_before_resend));
          } else {
            ++fresh;
            EXPECT_GE(ack.acked_seq(), static_cast<int64_t>(stored_before_resend));
            EXPECT_EQ(ack.node_id(), ack.acked_seq()) << "node ids stay dense";
          }
        },
        &resend_control);
    ASSERT_TRUE(resend.status.ok()) << resend.status;
    EXPECT_EQ(resend.acked, kKeyframes);
    EXPECT_EQ(static_cast<size_t>(duplicates_unseen), stored_before_resend - acked.size());
    EXPECT_EQ(static_cast<size_t>(fresh), kKeyframes - stored_before_resend);
    std::printf(
        "[ round %d ] %zu stored after restart (%lld committed but unacked); resend: %zu "
        "duplicate acks, %lld new\n",
        round, stored_before_resend, static_cast<long long>(duplicates_unseen),
        acked.size() + duplicates_unseen, static_cast<long long>(fresh));

    // 5. Nothing stored twice; the graph equals the uninterrupted one.
    absl::StatusOr<FullGraph> final_graph = Client()->GetGraph(map);
    ASSERT_TRUE(final_graph.ok()) << final_graph.status();
    ASSERT_EQ(final_graph->nodes.size(), static_cast<size_t>(kKeyframes));
    std::set<int64_t> seqs;
    for (const v1::GraphNode& node : final_graph->nodes) {
      EXPECT_TRUE(seqs.insert(node.seq()).second) << "seq " << node.seq() << " stored twice";
      const v1::GraphNode& expected = reference_by_seq.at(node.seq());
      EXPECT_EQ(node.id(), expected.id()) << "seq " << node.seq();
      EXPECT_NEAR(node.pose().x(), expected.pose().x(), 1e-9) << "seq " << node.seq();
      EXPECT_NEAR(node.pose().y(), expected.pose().y(), 1e-9) << "seq " << node.seq();
      EXPECT_NEAR(node.pose().theta(), expected.pose().theta(), 1e-9) << "seq " << node.seq();
      EXPECT_NEAR(node.variance(), expected.variance(), 1e-9) << "seq " << node.seq();
    }
    EXPECT_EQ(final_graph->edges.size(), reference->edges.size());
    EXPECT_EQ(final_graph->version, reference->version);
    EXPECT_EQ(DuplicateNodeRows(map), 0);
    EXPECT_EQ(JournalRows(map), kKeyframes);
  }
  ExpectIntegrityOk();
}

// SIGTERM while a robot streams: the stream in flight is served to its end
// (or to the shutdown deadline), loopmapd exits 0 saying it stopped cleanly,
// every ack the client got is in the database, and the file is sound.
TEST_F(DurabilityTest, SigtermWhileStreamingStopsCleanlyAndKeepsEveryAck) {
  const std::string map = "terminated";
  ASSERT_TRUE(Client()->CreateMap(map).ok());
  KeyframeFactoryOptions factory_options;
  factory_options.map = map;
  factory_options.image_every = 0;  // Descriptor-only: many keyframes in flight.
  const KeyframeFactory factory(factory_options);

  constexpr int kTerminateAfter = 100;
  std::map<int64_t, v1::KeyframeResult> acked;
  int64_t acked_after_term = 0;
  PacedStreamControl control;
  control.unpaced_budget = 500;
  const StreamSummary summary = StreamPaced(
      *Client(), factory, 0, 1'000'000, kWindow,
      [&](const v1::KeyframeResult& ack) {
        EXPECT_TRUE(acked.emplace(ack.acked_seq(), ack).second);
        if (control.unpaced) ++acked_after_term;
        if (acked.size() == kTerminateAfter) {
          EXPECT_TRUE(server_->SendTerminate().ok());
          control.unpaced = true;  // Send the last 500 without waiting.
        }
      },
      &control);
  ASSERT_GE(acked.size(), static_cast<size_t>(kTerminateAfter));
  // A clean shutdown serves the stream in flight (a 5 s grace period); if it
  // ended normally, everything sent was acked.
  EXPECT_GT(acked_after_term, 0) << "in-flight keyframes were dropped at SIGTERM";
  if (summary.status.ok()) {
    EXPECT_EQ(summary.acked, summary.sent);
  }
  std::printf("SIGTERM after %d acks: %lld sent, %zu acked (%lld after SIGTERM), stream %s\n",
              kTerminateAfter, static_cast<long long>(summary.sent), acked.size(),
              static_cast<long long>(acked_after_term), summary.status.ToString().c_str());

  absl::StatusOr<testing::ExitStatus> exit = server_->Wait(kExitTimeout);
  ASSERT_TRUE(exit.ok()) << exit.status();
  EXPECT_TRUE(exit->success()) << exit->ToString() << "; stderr:\n" << server_->ReadStderr();
  EXPECT_NE(server_->ReadStderr().find("loopmapd: stopped cleanly"), std::string::npos)
      << server_->ReadStderr();

  ExpectIntegrityOk();
  EXPECT_EQ(DuplicateNodeRows(map), 0);
  // A clean stop leaves no committed-but-unacked keyframe behind when the
  // stream ended normally.
  if (summary.status.ok()) {
    EXPECT_EQ(JournalRows(map), static_cast<int64_t>(acked.size()));
  }

  ASSERT_TRUE(server_->Restart().ok());
  absl::StatusOr<FullGraph> graph = Client()->GetGraph(map);
  ASSERT_TRUE(graph.ok()) << graph.status();
  std::map<int64_t, int64_t> node_by_seq;
  for (const v1::GraphNode& node : graph->nodes) node_by_seq[node.seq()] = node.id();
  for (const auto& [seq, ack] : acked) {
    auto it = node_by_seq.find(seq);
    ASSERT_NE(it, node_by_seq.end()) << "acked seq " << seq << " lost by SIGTERM";
    EXPECT_EQ(it->second, ack.node_id());
  }
  absl::StatusOr<testing::ExitStatus> second = server_->Terminate(kExitTimeout);
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_TRUE(second->success()) << second->ToString();
}

}  // namespace
}  // namespace loopmap
