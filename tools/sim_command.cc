// `loopmap sim --map M [--world W] [--seed N] [--steps K] [--out DIR]`: the
// closed-loop simulated robot (issue 5, item 6) against a live server. It
// drives RunClosedLoop() through a LockstepStream, then reads the final map
// back and measures it against the ground truth only the simulator knows:
// truth.csv, estimate.csv, closures.csv and run.png in DIR, and a one-line
// JSON summary on stdout.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_replace.h"
#include "base/status_macros.h"
#include "client/sim/closed_loop_run.h"
#include "client/sim/lockstep_stream.h"
#include "client/sim/run_picture.h"
#include "nlohmann/json.hpp"
#include "opencv2/imgcodecs.hpp"
#include "tools/commands.h"
#include "tools/json_convert.h"
#include "tools/sim_report.h"

namespace loopmap {
namespace {

namespace fs = std::filesystem;

// Paper §5.1: detection radius / drift rate = 1.5 m / 6 %.
constexpr double kDmaxM = 25.0;

Pose2 FromProto(const v1::Pose2D& p) { return {p.x(), p.y(), p.theta()}; }

// The map must be empty: node ids, seqs and the map frame all assume this
// robot is its only one and starts it.
absl::Status PrepareMap(MapClient& client, const std::string& map) {
  absl::StatusOr<v1::MapInfo> created = client.CreateMap(map);
  if (created.ok()) return absl::OkStatus();
  if (!absl::IsAlreadyExists(created.status())) return created.status();
  LM_ASSIGN_OR_RETURN(std::vector<v1::MapInfo> maps, client.ListMaps());
  for (const v1::MapInfo& info : maps) {
    if (info.name() == map && info.node_count() > 0) {
      return absl::FailedPreconditionError(
          absl::StrFormat("map \"%s\" already has %d nodes; sim needs an empty or new map", map,
                          info.node_count()));
    }
  }
  return absl::OkStatus();
}

sim::RunClosureState PictureState(v1::ClosureState state) {
  switch (state) {
    case v1::CLOSURE_STATE_ACCEPTED:
      return sim::RunClosureState::kAccepted;
    case v1::CLOSURE_STATE_PENDING:
      return sim::RunClosureState::kPending;
    case v1::CLOSURE_STATE_REVOKED:
      return sim::RunClosureState::kRevoked;
    default:
      return sim::RunClosureState::kOther;
  }
}

absl::Status WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) return absl::UnavailableError(absl::StrCat("write ", path.string(), " failed"));
  return absl::OkStatus();
}

std::string PoseCsv(const std::vector<std::pair<int64_t, Pose2>>& poses) {
  std::string csv = "seq,x,y,theta\n";
  for (const auto& [seq, p] : poses)
    absl::StrAppendFormat(&csv, "%d,%.6f,%.6f,%.6f\n", seq, p.x, p.y, p.theta);
  return csv;
}

std::string ClosuresCsv(const SimRunReport& report) {
  // measurement_error_m: how far the closure's relative pose puts the query
  // from where it truly is relative to the matched node.
  std::string csv =
      "closure_id,query_node,matched_node,state,true_distance_m,false,inliers,correction_m,"
      "measurement_error_m,detector,reason\n";
  for (const JudgedClosure& j : report.closures) {
    const Pose2 truth = Between(j.T_world_matched, j.T_world_query);
    const v1::Pose2D& claimed = j.closure.relative_pose();
    std::string reason = j.closure.reason();
    absl::StrReplaceAll({{"\"", "'"}}, &reason);
    absl::StrAppendFormat(
        &csv, "%d,%d,%d,%s,%.3f,%s,%d,%.3f,%.3f,%s,\"%s\"\n", j.closure.id(),
        j.closure.query_node(), j.closure.matched_node(), StateName(j.closure.state()),
        j.true_distance_m, j.false_closure ? "true" : "false", j.closure.inliers(),
        j.closure.distance_m(), std::hypot(claimed.x() - truth.x, claimed.y() - truth.y),
        j.closure.detector(), reason);
  }
  return csv;
}

// Per keyframe: what the server answered and what the robot did with it.
std::string StepsCsv(const sim::ClosedLoopRecord& record) {
  std::string csv =
      "seq,distance_m,node,mode,target_node,heading,validation_node,loop_outcome,closure_id,"
      "revocation,free_headings,steering\n";
  for (const sim::ClosedLoopStep& step : record.steps) {
    const v1::NavigationTarget& nav = step.ack.navigation();
    absl::StrAppendFormat(
        &csv, "%d,%.2f,%d,%s,%s,%s,%s,%s,%s,%d,%d,%s\n", step.seq, step.distance_m,
        step.ack.node_id(), v1::NavigationMode_Name(nav.mode()),
        nav.has_target() ? absl::StrCat(nav.target_node()) : "",
        nav.has_heading() ? absl::StrFormat("%.3f", nav.heading()) : "",
        nav.has_validation_node() ? absl::StrCat(nav.validation_node()) : "",
        v1::LoopOutcome_Name(step.ack.loop_outcome()),
        step.ack.has_closure() ? absl::StrCat(step.ack.closure().closure_id()) : "",
        step.ack.has_revocation() ? 1 : 0, step.free_relative.size(),
        sim::SteeringReasonName(step.steering.reason));
  }
  return csv;
}

absl::Status WriteOutputs(const fs::path& out, const sim::World& world,
                          const sim::ClosedLoopRecord& record, const FullGraph& graph,
                          const SimRunReport& report) {
  std::vector<std::pair<int64_t, Pose2>> truth, estimate;
  for (const sim::ClosedLoopStep& step : record.steps)
    truth.push_back({step.seq, step.T_world_robot});
  for (const v1::GraphNode& node : graph.nodes)
    estimate.push_back({node.seq(), FromProto(node.pose())});
  std::sort(estimate.begin(), estimate.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  LM_RETURN_IF_ERROR(WriteText(out / "truth.csv", PoseCsv(truth)));
  LM_RETURN_IF_ERROR(WriteText(out / "estimate.csv", PoseCsv(estimate)));
  LM_RETURN_IF_ERROR(WriteText(out / "closures.csv", ClosuresCsv(report)));
  LM_RETURN_IF_ERROR(WriteText(out / "steps.csv", StepsCsv(record)));

  sim::RunPictureInput picture;
  for (const auto& [seq, pose] : truth) picture.truth.push_back(pose);
  for (const auto& [seq, pose] : estimate) picture.estimate.push_back(pose);
  for (const sim::ClosedLoopStep& step : record.steps) {
    picture.validating.push_back(step.ack.navigation().mode() ==
                                 v1::NAVIGATION_MODE_ACTIVE_VALIDATION);
  }
  for (const JudgedClosure& j : report.closures) {
    const sim::RunClosureState state = PictureState(j.closure.state());
    if (state == sim::RunClosureState::kOther) continue;
    picture.closures.push_back({j.T_world_query, j.T_world_matched, state, j.false_closure});
  }
  const cv::Mat image = sim::RenderRunPicture(world, picture);
  const fs::path png = out / "run.png";
  try {
    if (!cv::imwrite(png.string(), image)) {
      return absl::UnavailableError(absl::StrCat(png.string(), ": cv::imwrite failed"));
    }
  } catch (const cv::Exception& e) {
    return absl::UnavailableError(absl::StrCat(png.string(), ": ", e.what()));
  }
  return absl::OkStatus();
}

struct SimFlags {
  sim::ClosedLoopOptions options;  // map, robot_id, seed, steps.
  std::string world = "loop";
  std::string out = "sim-run";
  bool quiet = false;
};

absl::Status RunSim(MapClient& client, const SimFlags& flags) {
  const sim::ClosedLoopOptions& options = flags.options;
  LM_RETURN_IF_ERROR(options.Validate());
  const std::string& world_name = flags.world;
  LM_ASSIGN_OR_RETURN(const sim::World world, sim::MakeWorld(world_name));
  const fs::path out = flags.out;
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) return absl::UnavailableError(absl::StrCat("create ", out.string(), ": ", ec.message()));
  LM_RETURN_IF_ERROR(PrepareMap(client, options.map));

  const bool quiet = flags.quiet;
  int restorations = 0, closures_seen = 0;
  sim::LockstepStream stream(client);
  absl::StatusOr<sim::ClosedLoopRecord> run =
      sim::RunClosedLoop(options, world, stream, [&](const sim::ClosedLoopStep& step) {
        restorations += step.ack.has_revocation();
        closures_seen += step.ack.loop_outcome() == v1::LOOP_OUTCOME_CLOSURE_ACCEPTED ||
                         step.ack.loop_outcome() == v1::LOOP_OUTCOME_CLOSURE_PENDING;
        if (quiet || ((step.seq + 1) % 10 != 0 && step.seq + 1 != options.steps)) return;
        std::fprintf(stderr, "  step %lld/%d: %.0f m, mode %s, closures %d, restorations %d\n",
                     static_cast<long long>(step.seq + 1), options.steps, step.distance_m,
                     v1::NavigationMode_Name(step.ack.navigation().mode()).c_str(), closures_seen,
                     restorations);
      });
  const absl::Status closed = stream.Close();
  if (!run.ok()) return run.status();
  LM_RETURN_IF_ERROR(closed);
  const sim::ClosedLoopRecord& record = *run;

  LM_ASSIGN_OR_RETURN(const FullGraph graph, client.GetGraph(options.map));
  LM_ASSIGN_OR_RETURN(const std::vector<v1::Closure> closures, client.ListClosures(options.map));
  SimReportOptions report_options;
  report_options.false_closure_m = world.false_closure_m();
  report_options.max_travel_m = kDmaxM;
  const SimRunReport report =
      JudgeSimRun(record, graph, closures, options.robot_id, report_options);
  LM_RETURN_IF_ERROR(WriteOutputs(out, world, record, graph, report));

  const nlohmann::json summary = {
      {"world", world_name},
      {"seed", options.seed},
      {"false_closure_m", report_options.false_closure_m},
      {"keyframes", record.steps.size()},
      {"distance_m", record.steps.back().distance_m},
      {"max_reach_m", report.max_reach_m},
      {"closures_accepted", report.accepted},
      {"closures_pending", report.pending},
      {"closures_revoked", report.revoked},
      {"false_closures_proposed", report.false_proposed},
      {"false_closures_revoked", report.false_revoked},
      {"true_closures_revoked", report.true_revoked},
      {"false_closures_left", report.false_left},
      {"odometry_rmse_m", report.error.odometry_rmse_m},
      {"map_rmse_m", report.error.map_rmse_m},
      {"max_stretch_m", report.max_stretch_m},
      {"stretches", report.stretches_m.size()},
      {"stretches_under_dmax", report.stretches_under_max_travel},
      {"dmax_m", kDmaxM},
      {"restorations", report.restorations},
      {"validation_keyframes", report.validation_keyframes},
      {"out", out.string()},
  };
  std::printf("%s\n", summary.dump().c_str());
  return absl::OkStatus();
}

}  // namespace

void AddSimCommand(CLI::App& parent, ChosenCommand& chosen) {
  auto flags = std::make_shared<SimFlags>();
  sim::ClosedLoopOptions& options = flags->options;
  CLI::App* command = parent.add_subcommand(
      "sim", "a closed-loop simulated robot obeying the server's navigation targets");
  AddMapFlag(*command, options.map);
  command->add_option("--world", flags->world, "simulator world: loop, aliased or aliased-near")
      ->capture_default_str();
  command->add_option("--seed", options.seed, "odometry noise seed")
      ->check(AtLeast(0))
      ->capture_default_str();
  command->add_option("--steps", options.steps, "keyframes sent")
      ->check(InRange(1, 100000))
      ->capture_default_str();
  command
      ->add_option("--out", flags->out,
                   "directory for truth.csv, estimate.csv, closures.csv, steps.csv, run.png")
      ->capture_default_str();
  command->add_option("--robot", options.robot_id, "robot id")->capture_default_str();
  command->add_flag("--quiet", flags->quiet, "no progress lines on stderr");
  RunsOnline(*command, chosen, flags, &RunSim);
}

}  // namespace loopmap
