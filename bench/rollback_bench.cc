// rollback_bench: restoration (rollback + replay of 10 inputs) at 1k, 10k and
// 100k nodes, through a real MapSession on a SQLite file, beside the two
// alternatives a rollback could be built from: reloading the map from the
// store (what a restart costs) and re-optimising the whole graph from
// scratch. Also the planner's target choice at each size, beside a plain
// sort of the nodes by variance (the textbook reading of "list L").
//
// The map: a robot on a 1000 m circle sending descriptor-only keyframes with
// exact odometry (so it revisits every place each lap). At N nodes it
// proposes a loop to the node one lap back with a score below the validation
// threshold: the closure is pending. Ten keyframes later, none of them a
// match, the validation times out and the map is restored: the ack of that
// tenth keyframe carries the whole rollback + replay. Three such cycles per
// size; medians.
//
// Prints one JSON object. Usage: rollback_bench [--sizes 1000,10000,100000]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <future>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "core/engine/prepare_keyframe.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "core/graph/optimizer/se2_problem.h"
#include "nlohmann/json.hpp"
#include "server/map_session.h"
#include "server/proto_convert.h"
#include "storage/sqlite/sqlite_map_store.h"
#include "tools/flags.h"
#include "unistd.h"

namespace loopmap {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

constexpr double kCircumference = 1000.0;

v1::Keyframe MakeKeyframe(int64_t seq) {
  const double a = 2 * std::numbers::pi * static_cast<double>(seq) / kCircumference;
  const double r = kCircumference / (2 * std::numbers::pi);
  v1::Keyframe k;
  k.set_map("bench");
  k.set_robot_id("r1");
  k.set_seq(seq);
  k.set_stamp(static_cast<double>(seq));
  k.mutable_odometry()->set_x(r * std::sin(a));
  k.mutable_odometry()->set_y(r * (1 - std::cos(a)));
  k.mutable_odometry()->set_theta(std::remainder(a, 2 * std::numbers::pi));
  k.set_raw_descriptor(std::string(32, static_cast<char>(seq % 251)));
  return k;
}

struct Sender {
  MapSession* session;
  const EngineOptions* options;
  std::vector<std::future<absl::StatusOr<v1::KeyframeResult>>> pending;

  void Submit(const v1::Keyframe& keyframe) {
    absl::StatusOr<PreparedKeyframe> prepared = PrepareKeyframe(FromProto(keyframe), *options);
    if (!prepared.ok()) {
      std::fprintf(stderr, "prepare: %s\n", prepared.status().ToString().c_str());
      std::exit(1);
    }
    auto promise = std::make_shared<std::promise<absl::StatusOr<v1::KeyframeResult>>>();
    pending.push_back(promise->get_future());
    session->Submit(
        *std::move(prepared), keyframe.SerializeAsString(),
        [promise](absl::StatusOr<v1::KeyframeResult> r) { promise->set_value(std::move(r)); });
  }
  // Waits for everything submitted; returns the last ack.
  v1::KeyframeResult Drain() {
    v1::KeyframeResult last;
    for (auto& f : pending) {
      absl::StatusOr<v1::KeyframeResult> r = f.get();
      if (!r.ok()) {
        std::fprintf(stderr, "keyframe: %s\n", r.status().ToString().c_str());
        std::exit(1);
      }
      last = *std::move(r);
    }
    pending.clear();
    return last;
  }
  // One keyframe alone, timed from submit to its durable ack.
  std::pair<v1::KeyframeResult, double> Timed(const v1::Keyframe& keyframe) {
    const auto start = Clock::now();
    Submit(keyframe);
    v1::KeyframeResult ack = Drain();
    return {ack, Ms(Clock::now() - start)};
  }
};

nlohmann::json RunSize(int64_t n) {
  const std::filesystem::path db = std::filesystem::temp_directory_path() /
                                   ("loopmap-rollback-bench-" + std::to_string(getpid()) + ".db");
  std::filesystem::remove(db);
  auto store = SqliteMapStore::Open(db.string(), SqliteOptions{});
  if (!store.ok()) std::exit(1);
  MapRecord map = *(*store)->CreateMap("bench", "");
  MapSessionOptions options;
  options.engine.validation.proposed_uncertain_below_score = 1.0;
  options.engine.validation.max_attempts = 10;
  SystemClock clock;
  auto session = MapSession::Open(store->get(), map, options, &clock);
  if (!session.ok()) std::exit(1);
  Sender sender{session->get(), &options.engine, {}};

  const auto build_start = Clock::now();
  for (int64_t seq = 1; seq <= n; ++seq) {
    sender.Submit(MakeKeyframe(seq));
    if (seq % 5000 == 0) {
      sender.Drain();
      std::fprintf(stderr, "  %lld/%lld nodes\n", static_cast<long long>(seq),
                   static_cast<long long>(n));
    }
  }
  sender.Drain();
  const double build_ms = Ms(Clock::now() - build_start);

  // A plain keyframe's ack at this size, for reference.
  std::vector<double> plain;
  int64_t seq = n;
  for (int i = 0; i < 9; ++i) plain.push_back(sender.Timed(MakeKeyframe(++seq)).second);
  std::sort(plain.begin(), plain.end());

  // Three cycles of: a doubtful proposal (pending, with a restoration point),
  // nine keyframes without a match, and a tenth that times the validation
  // out and restores. The medians are reported.
  std::vector<double> pending_times, restore_times, validation_times;
  int replayed = 0;
  for (int cycle = 0; cycle < 3; ++cycle) {
    v1::Keyframe proposal = MakeKeyframe(++seq);
    v1::ProposedLoop* loop = proposal.add_proposed_loops();
    loop->set_matched_node(seq - 1 - static_cast<int64_t>(kCircumference));
    loop->mutable_relative_pose();
    for (double c : {0.01, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.001}) loop->add_covariance(c);
    loop->set_score(0.5);
    loop->set_source("bench");
    auto [pending_ack, pending_ms] = sender.Timed(proposal);
    if (pending_ack.loop_outcome() != v1::LOOP_OUTCOME_CLOSURE_PENDING) {
      std::fprintf(stderr, "the proposal did not become pending: %s\n",
                   pending_ack.DebugString().c_str());
      std::exit(1);
    }
    pending_times.push_back(pending_ms);
    for (int i = 0; i < 9; ++i) {
      const double ms = sender.Timed(MakeKeyframe(++seq)).second;
      if (i == 8) validation_times.push_back(ms);
    }
    auto [restored_ack, restore_ms] = sender.Timed(MakeKeyframe(++seq));
    if (!restored_ack.has_revocation()) {
      std::fprintf(stderr, "no restoration: %s\n", restored_ack.DebugString().c_str());
      std::exit(1);
    }
    restore_times.push_back(restore_ms);
    replayed = restored_ack.revocation().replayed_inputs();
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double pending_ms = median(pending_times);
  const double restore_ms = median(restore_times);
  const double validation_ms = median(validation_times);

  // Alternative 1: reload the map from the store.
  session->reset();
  const auto reload_start = Clock::now();
  auto reopened = MapSession::Open(store->get(), map, options, &clock);
  const double reload_ms = Ms(Clock::now() - reload_start);
  if (!reopened.ok()) std::exit(1);

  // Alternative 2: re-optimise the whole graph from scratch (spanning-tree
  // initialisation, the optimiser's default), as if no restoration point existed.
  GraphPageRequest request;
  request.limit = 1 << 30;
  GraphPage page = *(*store)->ReadGraph(map.id, request);
  PoseGraph graph;
  for (const NodeRecord& node : page.nodes) {
    graph.nodes.push_back({node.id, node.T_world_node, node.variance});
  }
  for (const StoredEdge& edge : page.edges) graph.edges.push_back(edge.edge);
  Se2Problem problem = Se2ProblemFromPoseGraph(graph);
  problem.fixed = {NodeId(0)};
  const auto solve_start = Clock::now();
  absl::StatusOr<Se2OptimizerResult> solved = OptimizeSe2(problem, Se2OptimizerOptions{});
  const double solve_ms = Ms(Clock::now() - solve_start);

  // The planner's target choice at this size, beside sorting by variance.
  PlannerState state;
  state.mode = PlannerMode::kLoopClosing;
  state.distance_since_closure_m = 20;
  const NodeId robot = graph.nodes.back().id;
  std::vector<double> plan_ms;
  for (int i = 0; i < 21; ++i) {
    state.since_target_chosen_m = 1e9;  // Choose afresh every time.
    const auto start = Clock::now();
    PlannerDecision decision =
        PlanNextStep(state, {graph, robot, 1.0, std::nullopt, {}}, EngineOptions{}.planner);
    plan_ms.push_back(Ms(Clock::now() - start));
    if (!decision.target) std::exit(1);
  }
  std::sort(plan_ms.begin(), plan_ms.end());
  std::vector<double> sort_ms;
  for (int i = 0; i < 5; ++i) {
    const auto start = Clock::now();
    std::vector<const GraphNode*> by_variance;
    for (const GraphNode& node : graph.nodes) by_variance.push_back(&node);
    std::sort(by_variance.begin(), by_variance.end(),
              [](const GraphNode* a, const GraphNode* b) { return a->variance < b->variance; });
    sort_ms.push_back(Ms(Clock::now() - start));
  }
  std::sort(sort_ms.begin(), sort_ms.end());

  reopened->reset();
  store->reset();
  std::filesystem::remove(db);
  std::filesystem::remove(db.string() + "-wal");
  std::filesystem::remove(db.string() + "-shm");
  return {{"nodes", n},
          {"build_ms", build_ms},
          {"plain_keyframe_ack_ms_p50", plain[plain.size() / 2]},
          {"pending_keyframe_ack_ms", pending_ms},
          {"validation_keyframe_ack_ms", validation_ms},
          {"replayed_inputs", replayed},
          {"restore_and_replay_ack_ms", restore_ms},
          {"restore_and_replay_minus_validation_keyframe_ms", restore_ms - validation_ms},
          {"baseline_reload_map_ms", reload_ms},
          {"baseline_reoptimise_from_scratch_ms", solve_ms},
          {"reoptimise_ok", solved.ok()},
          {"planner_choice_ms_p50", plan_ms[plan_ms.size() / 2]},
          {"baseline_sort_by_variance_ms_p50", sort_ms[sort_ms.size() / 2]}};
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) {
  std::vector<int64_t> sizes = {1000, 10000, 100000};
  CLI::App app(
      "Restoration (rollback + replay of 10 inputs) through a real session on SQLite, beside "
      "reloading the map and re-optimising it",
      "rollback_bench");
  app.add_option("--sizes", sizes, "map sizes in nodes, comma-separated")
      ->delimiter(',')
      ->check(loopmap::AtLeast(1000))
      ->capture_default_str();
  if (std::optional<int> exit_code = loopmap::ParseBenchFlags(app, argc, argv)) {
    return *exit_code;
  }
  nlohmann::json runs = nlohmann::json::array();
  for (int64_t n : sizes) {
    std::fprintf(stderr, "rollback_bench: %lld nodes\n", static_cast<long long>(n));
    runs.push_back(loopmap::RunSize(n));
  }
  nlohmann::json out = {{"benchmark", "rollback_bench"}, {"runs", runs}};
  const double small = runs.front()["restore_and_replay_ack_ms"];
  const double large = runs.back()["restore_and_replay_ack_ms"];
  out["restore_ratio_largest_to_smallest"] = large / std::max(small, 1e-6);
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
