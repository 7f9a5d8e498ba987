// Bad input over the real socket (DESIGN.md section 7): each bad keyframe ends
// the stream with the right gRPC code and a message naming the keyframe and
// the field, the acks before it stay valid, and NOTHING is stored -- not a
// node, not a version, not a journal row. A repeated sequence number is
// idempotent. Unary calls refuse unknown ids and bad arguments likewise.
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/map_client.h"
#include "gtest/gtest.h"
#include "tests/testing/keyframe_factory.h"
#include "tests/testing/loopmapd_process.h"
#include "tests/testing/sqlite_probe.h"
#include "tests/testing/temp_dir.h"

namespace loopmap {
namespace {

using ::loopmap::testing::LoopmapdOptions;
using ::loopmap::testing::LoopmapdProcess;
using ::loopmap::testing::TempDir;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr char kRobot[] = "r1";

struct StreamOutcome {
  std::vector<v1::KeyframeResult> acks;
  absl::Status status;
};

// What a map holds, seen through the API and in the database file.
struct Stored {
  int64_t node_count = -1;     // ListMaps
  int64_t head_version = -1;   // ListMaps
  int64_t closure_count = -1;  // ListMaps
  int64_t graph_nodes = -1;    // GetGraph
  int64_t graph_version = -1;  // GetGraph
  int64_t journal_rows = -1;   // SQL, this map
  int64_t all_journal = -1;    // SQL, every map
  int64_t node_rows = -1;      // SQL, this map
  int64_t version_rows = -1;   // SQL, this map

  friend bool operator==(const Stored&, const Stored&) = default;
};

void PrintTo(const Stored& s, std::ostream* os) {
  *os << absl::StrFormat(
      "{ListMaps nodes %d version %d closures %d; GetGraph nodes %d version %d; SQL journal %d "
      "(all maps %d) nodes %d versions %d}",
      s.node_count, s.head_version, s.closure_count, s.graph_nodes, s.graph_version, s.journal_rows,
      s.all_journal, s.node_rows, s.version_rows);
}

class BadInputTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("loopmap-bad-input");
    LoopmapdOptions options;
    options.db = dir_->path() / "loopmap.db";
    absl::StatusOr<std::unique_ptr<LoopmapdProcess>> server = LoopmapdProcess::Start(options);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = server->release();
  }
  static void TearDownTestSuite() {
    if (server_ != nullptr) {
      absl::StatusOr<testing::ExitStatus> exit = server_->Terminate(std::chrono::seconds(30));
      EXPECT_TRUE(exit.ok() && exit->success())
          << (exit.ok() ? exit->ToString() : exit.status().ToString());
    }
    delete server_;
    server_ = nullptr;
    delete dir_;
    dir_ = nullptr;
  }

  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    client_ = std::make_unique<MapClient>(server_->NewChannel());
    // One map per test, named after it.
    map_ = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    for (char& c : map_) {
      if (c == '/') c = '-';
    }
    absl::StatusOr<v1::MapInfo> created = client_->CreateMap(map_);
    ASSERT_TRUE(created.ok()) << created.status();
  }

  static v1::Keyframe Good(const std::string& map, int64_t seq) {
    v1::Keyframe keyframe;
    keyframe.set_map(map);
    keyframe.set_robot_id(kRobot);
    keyframe.set_seq(seq);
    keyframe.set_stamp(static_cast<double>(seq));
    keyframe.mutable_odometry()->set_x(static_cast<double>(seq));
    keyframe.mutable_odometry()->set_y(0.5 * static_cast<double>(seq));
    keyframe.mutable_odometry()->set_theta(0.1 * static_cast<double>(seq));
    keyframe.set_raw_descriptor(std::string(1024, static_cast<char>('a' + seq % 26)));
    return keyframe;
  }
  v1::Keyframe Good(int64_t seq) const { return Good(map_, seq); }

  StreamOutcome Stream(const std::vector<v1::Keyframe>& keyframes) {
    StreamOutcome outcome;
    size_t next = 0;
    StreamSummary summary = client_->StreamKeyframes(
        [&](v1::Keyframe* keyframe) {
          if (next >= keyframes.size()) return false;
          *keyframe = keyframes[next++];
          return true;
        },
        [&](const v1::KeyframeResult& ack) { outcome.acks.push_back(ack); });
    outcome.status = summary.status;
    return outcome;
  }

  Stored Snapshot() {
    Stored s;
    absl::StatusOr<std::vector<v1::MapInfo>> maps = client_->ListMaps();
    EXPECT_TRUE(maps.ok()) << maps.status();
    if (maps.ok()) {
      for (const v1::MapInfo& info : *maps) {
        if (info.name() != map_) continue;
        s.node_count = info.node_count();
        s.head_version = info.head_version();
        s.closure_count = info.closure_count();
      }
    }
    absl::StatusOr<FullGraph> graph = client_->GetGraph(map_);
    EXPECT_TRUE(graph.ok()) << graph.status();
    if (graph.ok()) {
      s.graph_nodes = static_cast<int64_t>(graph->nodes.size());
      s.graph_version = graph->version;
    }
    const std::string where =
        absl::StrCat(" WHERE map_id = (SELECT map_id FROM maps WHERE name = '", map_, "')");
    s.journal_rows = Sql("SELECT COUNT(*) FROM journal" + where);
    s.all_journal = Sql("SELECT COUNT(*) FROM journal");
    s.node_rows = Sql("SELECT COUNT(*) FROM nodes" + where);
    s.version_rows = Sql("SELECT COUNT(*) FROM map_versions" + where);
    return s;
  }

  static int64_t Sql(const std::string& sql) {
    absl::StatusOr<int64_t> n = testing::QueryInt64(dir_->path() / "loopmap.db", sql);
    EXPECT_TRUE(n.ok()) << n.status();
    return n.value_or(-1);
  }

  static TempDir* dir_;
  static LoopmapdProcess* server_;
  std::unique_ptr<MapClient> client_;
  std::string map_;
};

TempDir* BadInputTest::dir_ = nullptr;
LoopmapdProcess* BadInputTest::server_ = nullptr;

// ---------------------------------------------------------------------------
// Bad keyframes, one per parameter.

struct BadKeyframe {
  std::string name;
  // Turns the good keyframe of seq 5 into the bad one (`map` is the test's).
  std::function<void(v1::Keyframe*)> spoil;
  absl::StatusCode code;
  // The field the message must name, as "...: FIELD ..." (the message format
  // of core/engine/prepare_keyframe.h), then other words it must contain.
  std::string field;
  std::vector<std::string> message_contains = {};
};

void PrintTo(const BadKeyframe& bad, std::ostream* os) { *os << bad.name; }

std::string ValidPng() { return testing::PlacePng(3); }

// A PNG whose header and end marker are intact but whose pixel data is noise.
std::string CorruptPng() {
  std::string png = ValidPng();
  for (size_t i = 40; i + 20 < png.size(); i += 3) png[i] = static_cast<char>(png[i] ^ 0x5A);
  return png;
}

std::vector<double> Covariance(size_t index, double value) {
  std::vector<double> c = {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.001};
  c[index] = value;
  return c;
}

void SetCovariance(v1::Keyframe* k, const std::vector<double>& c) {
  k->mutable_odometry_covariance()->Assign(c.begin(), c.end());
}

const std::vector<BadKeyframe>& BadKeyframes() {
  using absl::StatusCode;
  static const auto* cases = new std::vector<BadKeyframe>{
      {"NaNOdometryX",
       [](v1::Keyframe* k) { k->mutable_odometry()->set_x(kNaN); },
       StatusCode::kInvalidArgument,
       "odometry.x",
       {"NaN"}},
      {"NaNOdometryY",
       [](v1::Keyframe* k) { k->mutable_odometry()->set_y(kNaN); },
       StatusCode::kInvalidArgument,
       "odometry.y",
       {"NaN"}},
      {"NaNOdometryTheta",
       [](v1::Keyframe* k) { k->mutable_odometry()->set_theta(kNaN); },
       StatusCode::kInvalidArgument,
       "odometry.theta",
       {"NaN"}},
      {"InfOdometryX",
       [](v1::Keyframe* k) { k->mutable_odometry()->set_x(kInf); },
       StatusCode::kInvalidArgument,
       "odometry.x",
       {"inf"}},
      {"MinusInfOdometryY",
       [](v1::Keyframe* k) { k->mutable_odometry()->set_y(-kInf); },
       StatusCode::kInvalidArgument,
       "odometry.y",
       {"inf"}},
      {"InfOdometryTheta",
       [](v1::Keyframe* k) { k->mutable_odometry()->set_theta(kInf); },
       StatusCode::kInvalidArgument,
       "odometry.theta",
       {"inf"}},
      {"NaNStamp", [](v1::Keyframe* k) { k->set_stamp(kNaN); }, StatusCode::kInvalidArgument,
       "stamp"},
      {"EmptyPanoramicImage",
       [](v1::Keyframe* k) {
         k->clear_image();
         k->set_panoramic(true);
       },
       StatusCode::kInvalidArgument, "image"},
      {"ImageThatIsNotJpegOrPng",
       [](v1::Keyframe* k) {
         k->set_image("GIF89a definitely not a robot panorama");
         k->set_panoramic(true);
       },
       StatusCode::kInvalidArgument, "image"},
      {"GarbageAfterJpegMagic",
       [](v1::Keyframe* k) {
         k->set_image(std::string("\xff\xd8\xff\xe0", 4) + std::string(200, 'x'));
         k->set_panoramic(true);
       },
       StatusCode::kInvalidArgument, "image"},
      {"TruncatedPng",
       [](v1::Keyframe* k) {
         const std::string png = ValidPng();
         k->set_image(png.substr(0, png.size() / 2));
         k->set_panoramic(true);
       },
       StatusCode::kInvalidArgument, "image"},
      {"PngWithCorruptPixelData",
       [](v1::Keyframe* k) {
         k->set_image(CorruptPng());
         k->set_panoramic(true);
       },
       StatusCode::kInvalidArgument, "image"},
      {"ImageOverThe16MiBLimit",
       [](v1::Keyframe* k) {
         std::string big = ValidPng();
         big.resize((size_t{16} << 20) + 1, '\0');
         k->set_image(std::move(big));
         k->set_panoramic(true);
       },
       StatusCode::kInvalidArgument,
       "image",
       {"limit"}},
      {"DepthLengthNotTheImageWidth",
       [](v1::Keyframe* k) {
         k->set_image(ValidPng());
         k->set_panoramic(true);
         for (int i = 0; i < 100; ++i) k->add_depth(2.0f);
       },
       StatusCode::kInvalidArgument, "depth"},
      {"NaNDepth",
       [](v1::Keyframe* k) {
         k->set_image(ValidPng());
         k->set_panoramic(true);
         for (int i = 0; i < 320; ++i) k->add_depth(i == 7 ? std::nanf("") : 2.0f);
       },
       StatusCode::kInvalidArgument, "depth"},
      {"NegativeCovariance", [](v1::Keyframe* k) { SetCovariance(k, Covariance(0, -0.5)); },
       StatusCode::kInvalidArgument, "odometry_covariance"},
      {"HugeCovariance", [](v1::Keyframe* k) { SetCovariance(k, Covariance(4, 1e12)); },
       StatusCode::kInvalidArgument, "odometry_covariance"},
      {"NaNCovariance", [](v1::Keyframe* k) { SetCovariance(k, Covariance(8, kNaN)); },
       StatusCode::kInvalidArgument, "odometry_covariance"},
      {"CovarianceOfWrongSize",
       [](v1::Keyframe* k) {
         SetCovariance(k, std::vector<double>{0.1, 0.1, 0.1});
       },
       StatusCode::kInvalidArgument, "odometry_covariance"},
      {"EmptyRobotId", [](v1::Keyframe* k) { k->clear_robot_id(); }, StatusCode::kInvalidArgument,
       "robot_id"},
      {"NegativeSeq", [](v1::Keyframe* k) { k->set_seq(-5); }, StatusCode::kInvalidArgument, "seq"},
      {"OutOfOrderSeq",
       [](v1::Keyframe* k) { k->set_seq(3); },
       StatusCode::kInvalidArgument,
       "seq",
       {"out of order", "keyframe 3"}},
      {"UnknownMap",
       [](v1::Keyframe* k) { k->set_map("no-such-map"); },
       StatusCode::kNotFound,
       "map",
       {"no-such-map"}},
  };
  return *cases;
}

class BadKeyframeTest : public BadInputTest, public ::testing::WithParamInterface<BadKeyframe> {};

// Acked seqs 0, 2, 4 (gaps are allowed), then the bad keyframe as seq 5.
TEST_P(BadKeyframeTest, EndsTheStreamWithAnErrorNamingTheFieldAndStoresNothing) {
  const BadKeyframe& bad = GetParam();
  const StreamOutcome prefix = Stream({Good(0), Good(2), Good(4)});
  ASSERT_TRUE(prefix.status.ok()) << prefix.status;
  ASSERT_EQ(prefix.acks.size(), 3u);
  const Stored before = Snapshot();
  ASSERT_EQ(before.node_count, 3);
  ASSERT_EQ(before.journal_rows, 3);

  v1::Keyframe keyframe = Good(5);
  bad.spoil(&keyframe);
  // Good keyframes before the bad one in the same stream keep their acks.
  const StreamOutcome outcome = Stream({Good(6), keyframe});
  EXPECT_EQ(outcome.status.code(), bad.code) << outcome.status;
  EXPECT_NE(outcome.status.message().find(absl::StrCat(": ", bad.field)), std::string::npos)
      << "message \"" << outcome.status.message() << "\" does not name the field " << bad.field;
  for (const std::string& part : bad.message_contains) {
    EXPECT_NE(outcome.status.message().find(part), std::string::npos)
        << "message \"" << outcome.status.message() << "\" does not contain \"" << part << "\"";
  }
  EXPECT_NE(outcome.status.message().find(absl::StrCat("keyframe ", keyframe.seq())),
            std::string::npos)
      << "message does not name the keyframe: " << outcome.status.message();
  ASSERT_EQ(outcome.acks.size(), 1u) << outcome.status;
  EXPECT_EQ(outcome.acks[0].acked_seq(), 6);

  // Exactly the good keyframe was stored: one node, one version, one journal row.
  Stored expected = before;
  expected.node_count += 1;
  expected.graph_nodes += 1;
  expected.journal_rows += 1;
  expected.all_journal += 1;
  expected.node_rows += 1;
  expected.version_rows += 1;
  expected.head_version = outcome.acks[0].map_version();
  expected.graph_version = outcome.acks[0].map_version();
  EXPECT_EQ(Snapshot(), expected);

  // The refusal did not poison the map: the next good keyframe is processed.
  const StreamOutcome after = Stream({Good(7)});
  ASSERT_TRUE(after.status.ok()) << after.status;
  ASSERT_EQ(after.acks.size(), 1u);
  EXPECT_FALSE(after.acks[0].duplicate());
  EXPECT_EQ(after.acks[0].node_id(), 4);
}

INSTANTIATE_TEST_SUITE_P(All, BadKeyframeTest, ::testing::ValuesIn(BadKeyframes()),
                         [](const ::testing::TestParamInfo<BadKeyframe>& info) {
                           return info.param.name;
                         });

// ---------------------------------------------------------------------------
// Duplicates.

TEST_F(BadInputTest, RepeatedSeqGetsTheSameAckAgainAndStoresNothing) {
  const StreamOutcome first = Stream({Good(0), Good(1), Good(2)});
  ASSERT_TRUE(first.status.ok()) << first.status;
  ASSERT_EQ(first.acks.size(), 3u);
  const Stored before = Snapshot();

  // Seq 1 again, once as sent and once with different content: a repeat is
  // recognised by (robot, seq) alone. Then seq 2 twice in one stream.
  v1::Keyframe changed = Good(1);
  changed.mutable_odometry()->set_x(123.0);
  const StreamOutcome repeat = Stream({Good(1), changed, Good(2), Good(2)});
  ASSERT_TRUE(repeat.status.ok()) << repeat.status;
  ASSERT_EQ(repeat.acks.size(), 4u);
  const v1::KeyframeResult* originals[] = {&first.acks[1], &first.acks[1], &first.acks[2],
                                           &first.acks[2]};
  for (size_t i = 0; i < repeat.acks.size(); ++i) {
    SCOPED_TRACE(absl::StrCat("repeat ", i));
    const v1::KeyframeResult& ack = repeat.acks[i];
    const v1::KeyframeResult& original = *originals[i];
    EXPECT_TRUE(ack.duplicate());
    EXPECT_FALSE(original.duplicate());
    EXPECT_EQ(ack.acked_seq(), original.acked_seq());
    EXPECT_EQ(ack.node_id(), original.node_id());
    EXPECT_EQ(ack.map_version(), original.map_version());
    EXPECT_EQ(ack.pose().x(), original.pose().x());
    EXPECT_EQ(ack.pose().y(), original.pose().y());
    EXPECT_EQ(ack.pose().theta(), original.pose().theta());
    EXPECT_EQ(ack.variance(), original.variance());
    EXPECT_EQ(ack.loop_outcome(), original.loop_outcome());
  }
  EXPECT_EQ(Snapshot(), before);
}

TEST_F(BadInputTest, RepeatWithinOneBatchIsAnsweredFromTheBatch) {
  // Seq 0 and its repeat in one stream: the repeat may land in the same group
  // commit as the original.
  const StreamOutcome outcome = Stream({Good(0), Good(0), Good(1), Good(1), Good(1)});
  ASSERT_TRUE(outcome.status.ok()) << outcome.status;
  ASSERT_EQ(outcome.acks.size(), 5u);
  EXPECT_FALSE(outcome.acks[0].duplicate());
  EXPECT_TRUE(outcome.acks[1].duplicate());
  EXPECT_FALSE(outcome.acks[2].duplicate());
  EXPECT_TRUE(outcome.acks[3].duplicate());
  EXPECT_TRUE(outcome.acks[4].duplicate());
  EXPECT_EQ(outcome.acks[1].node_id(), outcome.acks[0].node_id());
  EXPECT_EQ(outcome.acks[1].map_version(), outcome.acks[0].map_version());
  EXPECT_EQ(outcome.acks[4].node_id(), outcome.acks[2].node_id());
  const Stored stored = Snapshot();
  EXPECT_EQ(stored.node_count, 2);
  EXPECT_EQ(stored.graph_nodes, 2);
  EXPECT_EQ(stored.node_rows, 2);
  EXPECT_EQ(stored.journal_rows, 2);
}

// ---------------------------------------------------------------------------
// Unary calls.

void ExpectError(const absl::Status& status, absl::StatusCode code, const std::string& part) {
  EXPECT_EQ(status.code(), code) << status;
  EXPECT_NE(status.message().find(part), std::string::npos)
      << "message \"" << status.message() << "\" does not contain \"" << part << "\"";
}

TEST_F(BadInputTest, GetGraphOfAnUnknownMapIsNotFound) {
  ExpectError(client_->GetGraph("atlantis").status(), absl::StatusCode::kNotFound, "atlantis");
}

TEST_F(BadInputTest, GetGraphAtANegativeVersionIsInvalidArgument) {
  ExpectError(client_->GetGraph(map_, -1).status(), absl::StatusCode::kInvalidArgument, "version");
}

TEST_F(BadInputTest, GetGraphWithANegativePageSizeIsInvalidArgument) {
  ExpectError(client_->GetGraph(map_, 0, -3).status(), absl::StatusCode::kInvalidArgument,
              "page_size");
}

TEST_F(BadInputTest, GetGraphAtAVersionThatDoesNotExistIsNotFound) {
  ASSERT_TRUE(Stream({Good(0), Good(1)}).status.ok());
  const Stored stored = Snapshot();
  ASSERT_GT(stored.head_version, 0);
  // The existing versions read back; one past the head does not.
  EXPECT_TRUE(client_->GetGraph(map_, stored.head_version).ok());
  ExpectError(client_->GetGraph(map_, stored.head_version + 1).status(),
              absl::StatusCode::kNotFound, "version");
  ExpectError(client_->GetGraph(map_, 999'999).status(), absl::StatusCode::kNotFound, "version");
}

TEST_F(BadInputTest, GetClosureOfAnUnknownIdIsNotFound) {
  ASSERT_TRUE(Stream({Good(0), Good(1)}).status.ok());
  ExpectError(client_->GetClosure(map_, 4242).status(), absl::StatusCode::kNotFound,
              "closure 4242");
  ExpectError(client_->GetClosure("atlantis", 0).status(), absl::StatusCode::kNotFound, "atlantis");
}

TEST_F(BadInputTest, ListCallsOnAnUnknownMapAreNotFound) {
  ExpectError(client_->ListClosures("atlantis").status(), absl::StatusCode::kNotFound, "atlantis");
  ExpectError(client_->ListVersions("atlantis").status(), absl::StatusCode::kNotFound, "atlantis");
}

TEST_F(BadInputTest, CreateMapWithAnEmptyNameIsInvalidArgument) {
  ExpectError(client_->CreateMap("").status(), absl::StatusCode::kInvalidArgument, "name");
}

TEST_F(BadInputTest, CreateMapTwiceIsAlreadyExistsAndKeepsTheFirst) {
  ASSERT_TRUE(Stream({Good(0)}).status.ok());
  const Stored before = Snapshot();
  ExpectError(client_->CreateMap(map_).status(), absl::StatusCode::kAlreadyExists, map_);
  EXPECT_EQ(Snapshot(), before);
}

}  // namespace
}  // namespace loopmap
