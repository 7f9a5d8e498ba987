// `loopmap replay --map NAME DIR`: streams a keyframe log into the server like
// a robot would, with progress, and a summary that always names the last
// acked sequence number, even when the server dies mid-stream.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "client/datasets/carmen_reader.h"
#include "client/datasets/fleet_split.h"
#include "client/datasets/keyframe_selector.h"
#include "client/datasets/kitti_reader.h"
#include "client/datasets/odometry_drift.h"
#include "client/graph_io/graph_file_keyframes.h"
#include "client/graph_io/se2_graph_io.h"
#include "client/keyframe_log_source.h"
#include "client/tuc/tuc_run.h"
#include "tools/commands.h"
#include "tools/fleet_stream.h"
#include "tools/json_convert.h"
#include "tools/map_render.h"
#include "tools/replay_input.h"
#include "tools/trajectory_error.h"

namespace loopmap {

namespace {

struct ReplayFlags {
  std::string map;
  std::string format = "log";
  std::string path;
  std::string times;  // kitti: the sequence's times.txt; empty: 10 Hz.
  std::string robot = "robot-1";
  bool no_panoramic = false;  // log.
  bool quiet = false;
  std::string out;             // PNG of the final map; empty: none.
  std::string gt;              // tuc.
  TucOptions tuc;              // tuc: min_score.
  OdometryDriftOptions drift;  // carmen: level, seed.
  int fleet_sessions = 0;      // carmen: cut into this many concurrent robots; 0: one.
};

struct ImportFlags {
  std::string map;
  std::string path;
  std::string robot = "robot-1";
  bool quiet = false;
  std::string out;
};

absl::StatusOr<ReplayInput> OpenKeyframeLog(const ReplayFlags& flags) {
  const std::string& dir = flags.path;
  LM_ASSIGN_OR_RETURN(KeyframeLogSource source,
                      KeyframeLogSource::Open(dir, flags.map, flags.robot, !flags.no_panoramic));
  auto shared = std::make_shared<KeyframeLogSource>(std::move(source));
  ReplayInput input;
  input.size = shared->size();
  input.rows = shared->rows();
  input.fill = [shared](size_t i, v1::Keyframe* keyframe) { return shared->Fill(i, keyframe); };
  input.description = dir;
  return input;
}

// The TUC SLAM dataset: odometry keyframes carrying the dataset's appearance
// loop candidates as robot-proposed loops.
absl::StatusOr<ReplayInput> OpenTuc(const ReplayFlags& flags) {
  const std::string& map = flags.map;
  const std::string& robot = flags.robot;
  const TucOptions& options = flags.tuc;
  LM_ASSIGN_OR_RETURN(TucRun run, ReadTucRun(flags.path, flags.gt, options));
  auto shared = std::make_shared<TucRun>(std::move(run));
  ReplayInput input;
  input.size = shared->keyframes.size();
  for (const TucKeyframe& keyframe : shared->keyframes) {
    input.rows.push_back(
        {keyframe.seq, keyframe.stamp, keyframe.T_odom_robot, "", "", "", keyframe.ground_truth});
  }
  const double sigma = options.candidate_position_sigma_m;
  input.fill = [shared, map, robot, sigma](size_t i, v1::Keyframe* out) {
    const TucKeyframe& keyframe = shared->keyframes[i];
    out->set_map(map);
    out->set_robot_id(robot);
    out->set_seq(keyframe.seq);
    out->set_stamp(keyframe.stamp);
    out->mutable_odometry()->set_x(keyframe.T_odom_robot.x);
    out->mutable_odometry()->set_y(keyframe.T_odom_robot.y);
    out->mutable_odometry()->set_theta(keyframe.T_odom_robot.theta);
    for (const TucCandidate& candidate : keyframe.candidates) {
      v1::ProposedLoop* loop = out->add_proposed_loops();
      loop->set_matched_stamp(candidate.matched_stamp);
      loop->mutable_relative_pose();  // Identity: "I am where I was then".
      const double c[9] = {sigma * sigma, 0, 0, 0, sigma * sigma, 0, 0, 0, M_PI * M_PI};
      for (double v : c) loop->add_covariance(v);
      loop->set_score(candidate.score);
      loop->set_source("tuc_appearance");
    }
    return absl::OkStatus();
  };
  input.description = absl::StrFormat("%s (%d of %d candidates sent)", flags.path,
                                      shared->candidates_sent, shared->candidates_read);
  return input;
}

// A CARMEN laser log: scans with odometry interpolated at their stamps, a
// keyframe every 0.5 m / 0.35 rad, the corrected poses as ground truth.
// --odometry-drift F [--seed N] corrupts the keyframes' odometry like wheel
// odometry at level F (odometry_drift.h).
absl::StatusOr<ReplayInput> OpenCarmen(const ReplayFlags& flags) {
  const std::string& map = flags.map;
  const std::string& robot = flags.robot;
  const OdometryDriftOptions& drift = flags.drift;
  LM_RETURN_IF_ERROR(drift.Validate());
  LM_ASSIGN_OR_RETURN(CarmenLog log, ReadCarmenLog(flags.path));
  if (!log.warning.empty())
    std::fprintf(stderr, "loopmap replay: warning: %s\n", log.warning.c_str());
  std::vector<Pose2> odometry;
  for (const CarmenScan& scan : log.scans) odometry.push_back(scan.T_odom_robot);
  const std::vector<size_t> selected = SelectKeyframes(odometry);
  auto shared = std::make_shared<std::vector<CarmenScan>>();
  for (size_t i : selected) shared->push_back(std::move(log.scans[i]));
  // Keyframes are selected on the log's odometry; the motions between them
  // are then corrupted (odometry_drift.h), as a robot's wheels would report.
  std::vector<Pose2> keyframe_odometry;
  for (const CarmenScan& scan : *shared) keyframe_odometry.push_back(scan.T_odom_robot);
  LM_ASSIGN_OR_RETURN(keyframe_odometry, DriftOdometry(keyframe_odometry, drift));
  for (size_t k = 0; k < shared->size(); ++k) (*shared)[k].T_odom_robot = keyframe_odometry[k];
  ReplayInput input;
  // A fleet: each session a robot of its own whose odometry starts at zero
  // (fleet_split.h); seq stays the keyframe's index in the whole log.
  auto robot_of = std::make_shared<std::vector<std::string>>(shared->size(), robot);
  if (flags.fleet_sessions > 0) {
    FleetSplitOptions split;
    split.sessions = flags.fleet_sessions;
    split.seed = drift.seed;
    LM_ASSIGN_OR_RETURN(input.sessions, SplitIntoSessions(shared->size(), split));
    for (size_t s = 0; s < input.sessions.size(); ++s) {
      const SessionRange range = input.sessions[s];
      input.robots.push_back(absl::StrFormat("%s-s%d", robot, s + 1));
      const std::vector<Pose2> zeroed = ReZeroedOdometry(keyframe_odometry, range);
      for (size_t k = range.begin; k < range.end; ++k) {
        (*shared)[k].T_odom_robot = zeroed[k - range.begin];
        (*robot_of)[k] = input.robots.back();
      }
    }
  }
  input.size = shared->size();
  for (size_t k = 0; k < shared->size(); ++k) {
    const CarmenScan& scan = (*shared)[k];
    input.rows.push_back(
        {static_cast<int64_t>(k), scan.stamp, scan.T_odom_robot, "", "", "", scan.T_world_robot});
  }
  input.fill = [shared, map, robot_of](size_t k, v1::Keyframe* out) {
    const CarmenScan& scan = (*shared)[k];
    out->set_map(map);
    out->set_robot_id((*robot_of)[k]);
    out->set_seq(static_cast<int64_t>(k));
    out->set_stamp(scan.stamp);
    out->mutable_odometry()->set_x(scan.T_odom_robot.x);
    out->mutable_odometry()->set_y(scan.T_odom_robot.y);
    out->mutable_odometry()->set_theta(scan.T_odom_robot.theta);
    out->mutable_scan()->set_angle_min(static_cast<float>(scan.scan.angle_min));
    out->mutable_scan()->set_angle_increment(static_cast<float>(scan.scan.angle_increment));
    out->mutable_scan()->mutable_ranges()->Assign(scan.scan.ranges.begin(), scan.scan.ranges.end());
    return absl::OkStatus();
  };
  input.description = absl::StrFormat(
      "%s (%d of %d scans as keyframes%s)", flags.path, shared->size(), odometry.size(),
      drift.level > 0 || flags.fleet_sessions > 0
          ? absl::StrFormat(", odometry drift %g, seed %d", drift.level, drift.seed)
          : "");
  return input;
}

// A KITTI odometry sequence's ground-truth poses, projected onto the ground
// plane, as odometry-only keyframes (no scans: the Velodyne clouds are not in
// LOOPMAP_DATA) every 1 m / 0.35 rad; the same poses serve as ground truth.
// Stamps come from an optional second path, the sequence's times.txt, or else
// 0.1 s per frame (10 Hz).
absl::StatusOr<ReplayInput> OpenKitti(const ReplayFlags& flags) {
  const std::string& map = flags.map;
  const std::string& robot = flags.robot;
  LM_ASSIGN_OR_RETURN(KittiPoses poses, ReadKittiPoses(flags.path));
  const size_t frames = poses.T_world_robot.size();
  std::vector<double> stamps(frames);
  if (!flags.times.empty()) {
    const std::string& times_path = flags.times;
    LM_ASSIGN_OR_RETURN(stamps, ReadKittiTimes(times_path));
    if (stamps.size() != frames) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s has %d times for %d poses", times_path, stamps.size(), frames));
    }
  } else {
    for (size_t i = 0; i < frames; ++i) stamps[i] = 0.1 * static_cast<double>(i);
  }
  // At 10 Hz the car moves 0.8 m per frame on average (00, 08; at most
  // 1.34 m), so the CARMEN 0.5 m would keep almost every frame; 1 m still
  // leaves no gap a revisit (< 3 m, see KittiRevisitOptions) could fall into.
  const std::vector<size_t> selected =
      SelectKeyframes(poses.T_world_robot, {.min_translation_m = 1.0, .min_rotation_rad = 0.35});
  auto rows = std::make_shared<std::vector<KeyframeLogRow>>();
  for (size_t k = 0; k < selected.size(); ++k) {
    const Pose2& pose = poses.T_world_robot[selected[k]];
    rows->push_back({static_cast<int64_t>(k), stamps[selected[k]], pose, "", "", "", pose});
  }
  ReplayInput input;
  input.size = rows->size();
  input.rows = *rows;
  input.fill = [rows, map, robot](size_t k, v1::Keyframe* out) {
    const KeyframeLogRow& row = (*rows)[k];
    out->set_map(map);
    out->set_robot_id(robot);
    out->set_seq(row.seq);
    out->set_stamp(row.stamp);
    out->mutable_odometry()->set_x(row.odom.x);
    out->mutable_odometry()->set_y(row.odom.y);
    out->mutable_odometry()->set_theta(row.odom.theta);
    return absl::OkStatus();
  };
  input.description =
      absl::StrFormat("%s (%d of %d frames as keyframes)", flags.path, rows->size(), frames);
  return input;
}

void SetPose(const Pose2& pose, v1::Pose2D* out) {
  out->set_x(pose.x);
  out->set_y(pose.y);
  out->set_theta(pose.theta);
}

// A 2-D pose-graph file (g2o or TORO) as one robot's keyframes: odometry
// chained from its odometry edges, its loop edges proposed to the server
// (graph_file_keyframes.h). Stamps are the node index in seconds, which the
// proposals name their matched keyframe by. No ground truth.
absl::StatusOr<ReplayInput> OpenGraphFile(const std::string& path, const std::string& map,
                                          const std::string& robot) {
  LM_ASSIGN_OR_RETURN(Se2GraphFile graph, ReadSe2GraphFile(path));
  LM_ASSIGN_OR_RETURN(std::vector<GraphFileKeyframe> keyframes, GraphFileKeyframes(graph));
  auto shared = std::make_shared<std::vector<GraphFileKeyframe>>(std::move(keyframes));
  ReplayInput input;
  input.size = shared->size();
  size_t loops = 0;
  for (size_t k = 0; k < shared->size(); ++k) {
    input.rows.push_back({static_cast<int64_t>(k), static_cast<double>(k),
                          (*shared)[k].T_odom_robot, "", "", "", std::nullopt});
    loops += (*shared)[k].loops.size();
    input.most_proposed_loops = std::max(input.most_proposed_loops, (*shared)[k].loops.size());
  }
  input.fill = [shared, map, robot](size_t k, v1::Keyframe* out) {
    const GraphFileKeyframe& keyframe = (*shared)[k];
    out->set_map(map);
    out->set_robot_id(robot);
    out->set_seq(static_cast<int64_t>(k));
    out->set_stamp(static_cast<double>(k));
    SetPose(keyframe.T_odom_robot, out->mutable_odometry());
    if (k > 0) {
      for (double v : keyframe.odometry_covariance) out->add_odometry_covariance(v);
    }
    for (const GraphFileLoop& loop : keyframe.loops) {
      v1::ProposedLoop* proposed = out->add_proposed_loops();
      proposed->set_matched_stamp(static_cast<double>(loop.matched));
      SetPose(loop.T_matched_query, proposed->mutable_relative_pose());
      for (double v : loop.covariance) proposed->add_covariance(v);
      proposed->set_score(1.0);
      proposed->set_source("graph_file");
    }
    return absl::OkStatus();
  };
  input.description =
      absl::StrFormat("%s (%d nodes, %d loop edges proposed)", path, shared->size(), loops);
  return input;
}

// Accepted closures whose two nodes are far apart in ground truth.
void PrintClosureTruth(MapClient& client, const std::string& map,
                       const std::vector<KeyframeLogRow>& rows, const FullGraph& graph) {
  absl::StatusOr<std::vector<v1::Closure>> closures = client.ListClosures(map);
  if (!closures.ok()) return;
  const ClosureTruth truth(rows, graph);
  int judged = 0, far = 0, near = 0;
  double worst = 0;
  absl::flat_hash_map<int64_t, bool> closed;  // By query seq: an accepted loop <= 2 m.
  for (const v1::Closure& closure : *closures) {
    if (closure.state() != v1::CLOSURE_STATE_ACCEPTED) continue;
    const std::optional<double> distance = truth.Distance(closure);
    if (!distance) continue;
    const double d = *distance;
    const auto query = static_cast<size_t>(closure.query_node());
    ++judged;
    worst = std::max(worst, d);
    if (d > 2.0) ++far;
    if (d < 1.0) ++near;
    if (d <= 2.0) closed[graph.nodes[query].seq()] = true;
  }
  if (judged > 0) {
    std::printf(
        "accepted closures with ground truth: %d, false (> 2 m apart in truth): %d, "
        "true (< 1 m): %d, largest true distance %.2f m\n",
        judged, far, near, worst);
  }
  // Revisit recall: keyframes within 1 m (in truth) of an earlier one at
  // least 8 m back along the true path (the detector's recent exclusion), and
  // how many of them closed an accepted loop that is not false.
  std::vector<double> travelled(rows.size(), 0.0);
  for (size_t i = 1; i < rows.size(); ++i) {
    travelled[i] = travelled[i - 1];
    if (rows[i].ground_truth && rows[i - 1].ground_truth) {
      travelled[i] += Distance(*rows[i].ground_truth, *rows[i - 1].ground_truth);
    }
  }
  // A revisit "facing" the earlier pass has a heading within 90 degrees of
  // it: a front laser's half-circle then shares at least half its view. One
  // in the opposite direction sees other walls (aces: 45 of its 103).
  int revisits = 0, revisits_closed = 0, facing = 0, facing_closed = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].ground_truth) continue;
    bool revisit = false, faces = false;
    for (size_t j = 0; j < i; ++j) {
      if (!rows[j].ground_truth || travelled[i] - travelled[j] < 8.0 ||
          Distance(*rows[i].ground_truth, *rows[j].ground_truth) >= 1.0) {
        continue;
      }
      revisit = true;
      faces =
          faces ||
          std::abs(WrapAngle(rows[i].ground_truth->theta - rows[j].ground_truth->theta)) < M_PI / 2;
    }
    if (!revisit) continue;
    const bool was_closed = closed.contains(rows[i].seq);
    ++revisits;
    revisits_closed += was_closed;
    facing += faces;
    facing_closed += faces && was_closed;
  }
  if (revisits > 0) {
    std::printf("revisits in truth: %d keyframes, %d closed: recall %.3f\n", revisits,
                revisits_closed, static_cast<double>(revisits_closed) / revisits);
  }
  if (facing > 0) {
    std::printf(
        "revisits facing the earlier pass (within 90 deg): %d keyframes, %d closed: "
        "recall %.3f\n",
        facing, facing_closed, static_cast<double>(facing_closed) / facing);
  }
}

// One robot's stream of every keyframe, in order.
absl::Status StreamInOrder(MapClient& client, const std::string& map, ReplayInput& source,
                           bool quiet) {
  const size_t total = source.size;
  std::fprintf(stderr, "replaying %zu keyframes from %s into map \"%s\"\n", total,
               source.description.c_str(), map.c_str());

  size_t next = 0;
  absl::Status read_error;
  int64_t closures = 0;
  size_t acked = 0;
  const size_t progress_every = std::max<size_t>(1, total / 20);
  StreamSummary summary = client.StreamKeyframes(
      [&](v1::Keyframe* keyframe) {
        if (next >= total) return false;
        read_error = source.fill(next++, keyframe);
        return read_error.ok();
      },
      [&](const v1::KeyframeResult& ack) {
        if (ack.loop_outcome() == v1::LOOP_OUTCOME_CLOSURE_ACCEPTED ||
            ack.loop_outcome() == v1::LOOP_OUTCOME_CLOSURE_PENDING) {
          closures += 1 + ack.additional_closures();
          if (!quiet) {
            std::fprintf(stderr, "  seq %lld: closure %lld node %lld ~ node %lld (%d inliers)\n",
                         static_cast<long long>(ack.acked_seq()),
                         static_cast<long long>(ack.closure().closure_id()),
                         static_cast<long long>(ack.node_id()),
                         static_cast<long long>(ack.closure().matched_node()),
                         ack.closure().inliers());
          }
        }
        if (++acked % progress_every == 0 || acked == total) {
          std::fprintf(stderr, "  %3zu%%  acked seq %lld\n", 100 * acked / total,
                       static_cast<long long>(ack.acked_seq()));
        }
      });
  std::printf("sent %lld, acked %lld, last acked seq %lld, closures %lld\n",
              static_cast<long long>(summary.sent), static_cast<long long>(summary.acked),
              static_cast<long long>(summary.last_acked_seq), static_cast<long long>(closures));
  std::fflush(stdout);
  LM_RETURN_IF_ERROR(read_error);
  LM_RETURN_IF_ERROR(summary.status);
  if (summary.acked != static_cast<int64_t>(total)) {
    return absl::DataLossError(
        absl::StrFormat("only %d of %d keyframes were acked", summary.acked, total));
  }
  return absl::OkStatus();
}

// What the map ended as: trajectory error against the rows' truth, closures
// judged by it, a fleet's frames, and the picture.
absl::Status Measure(MapClient& client, const std::string& map, const ReplayInput& source,
                     const std::string& out) {
  absl::StatusOr<FullGraph> graph = client.GetGraph(map);
  if (graph.ok()) {
    const TrajectoryError error = ComputeTrajectoryError(source.rows, *graph);
    if (error.compared > 0) {
      std::printf(
          "trajectory error over %d nodes: odometry RMSE %.3f m (max %.3f), "
          "map RMSE %.3f m (max %.3f)\n",
          error.compared, error.odometry_rmse_m, error.odometry_max_m, error.map_rmse_m,
          error.map_max_m);
      std::printf("after rigid alignment: odometry RMSE %.3f m, map RMSE %.3f m\n",
                  error.odometry_aligned_rmse_m, error.map_aligned_rmse_m);
    }
    PrintClosureTruth(client, map, source.rows, *graph);
    if (!source.sessions.empty()) PrintFleetSummary(client, map, source.rows, *graph);
    if (!out.empty()) {
      // The final map over its ground truth, closures coloured by state.
      LM_ASSIGN_OR_RETURN(std::vector<v1::Closure> closures, client.ListClosures(map));
      MapRenderOptions options;
      options.title = absl::StrFormat("map \"%s\" after %s", map, source.description);
      // Truth rigidly aligned to the map: its shape error, as the aligned
      // RMSE above (anchored at the first pose, a heading error there would
      // turn the whole picture).
      if (error.compared > 0) options.ground_truth = GroundTruthAlignedToMap(source.rows, *graph);
      LM_RETURN_IF_ERROR(RenderMapPng(*graph, closures, options, out));
      std::printf("wrote %s\n", out.c_str());
    }
  }
  return absl::OkStatus();
}

// Streams `source` into `map` with progress (each closure too unless
// `quiet`), then measures the result; draws the final map into `out` unless
// it is empty.
absl::Status Stream(MapClient& client, const std::string& map, ReplayInput& source, bool quiet,
                    const std::string& out) {
  if (!source.sessions.empty()) {
    LM_RETURN_IF_ERROR(StreamSessions(client, source, quiet));
  } else {
    LM_RETURN_IF_ERROR(StreamInOrder(client, map, source, quiet));
  }
  return Measure(client, map, source, out);
}

absl::Status RunReplay(MapClient& client, const ReplayFlags& flags) {
  if (!flags.times.empty() && flags.format != "kitti") {
    return absl::InvalidArgumentError(
        "usage: replay --map NAME [--format log|tuc|carmen] PATH, or --format kitti POSES.txt "
        "[TIMES.txt]");
  }
  absl::StatusOr<ReplayInput> opened;
  if (flags.format == "log") {
    opened = OpenKeyframeLog(flags);
  } else if (flags.format == "tuc") {
    opened = OpenTuc(flags);
  } else if (flags.format == "carmen") {
    opened = OpenCarmen(flags);
  } else {
    opened = OpenKitti(flags);
  }
  if (!opened.ok()) return opened.status();
  return Stream(client, flags.map, *opened, flags.quiet, flags.out);
}

absl::Status RunImport(MapClient& client, const ImportFlags& flags) {
  const std::string& map = flags.map;
  // The whole file is read and checked before the map is created, so a bad
  // file changes nothing on the server.
  LM_ASSIGN_OR_RETURN(ReplayInput input, OpenGraphFile(flags.path, map, flags.robot));
  // Every loop of the file may close, not only one per node: the map is to
  // hold the file's graph (each loop still passes the server's gate).
  v1::MapOptions options;
  options.set_proposed_loops_per_keyframe(
      static_cast<uint32_t>(std::max<size_t>(1, input.most_proposed_loops)));
  LM_ASSIGN_OR_RETURN(v1::MapInfo created, client.CreateMap(map, options));
  std::fprintf(stderr, "created map \"%s\"\n", created.name().c_str());
  return Stream(client, map, input, flags.quiet, flags.out);
}

}  // namespace

void AddReplayCommand(CLI::App& parent, ChosenCommand& chosen) {
  auto flags = std::make_shared<ReplayFlags>();
  CLI::App* command = parent.add_subcommand(
      "replay",
      "stream a recorded run into a map as a robot would (--format log|tuc|carmen|kitti)");
  command->footer(
      "log: a keyframe-log directory (loopmap simulate); tuc: the TUC SLAM dataset's INPUT.txt, "
      "its loop candidates proposed; carmen: a CARMEN laser log (.log or .log.gz); kitti: a KITTI "
      "odometry sequence's poses, odometry only");
  AddMapFlag(*command, flags->map);
  command->add_option("PATH", flags->path, "the run; kitti: the sequence's POSES.txt")->required();
  command->add_option("TIMES", flags->times, "kitti: the sequence's times.txt (default 10 Hz)");
  command->add_option("--format", flags->format, "what PATH is")
      ->check(CLI::IsMember({"log", "tuc", "carmen", "kitti"}))
      ->capture_default_str();
  command->add_option("--robot", flags->robot, "robot id the keyframes are sent as")
      ->capture_default_str();
  command->add_flag("--no-panoramic", flags->no_panoramic,
                    "log: mark the keyframes' images as not panoramic");
  command->add_flag("--quiet", flags->quiet, "no line per closure on stderr");
  command->add_option("--out", flags->out, "PNG of the final map over its ground truth");
  command->add_option("--gt", flags->gt, "tuc: ground-truth file");
  command
      ->add_option("--min-score", flags->tuc.min_score,
                   "tuc: loop candidates scoring below this are not sent")
      ->capture_default_str();
  command
      ->add_option("--odometry-drift", flags->drift.level,
                   "carmen: drift the odometry like wheel odometry at this level (0 to 0.5; "
                   "0 = as logged)")
      ->capture_default_str();
  command
      ->add_option("--seed", flags->drift.seed,
                   "carmen: seed of the odometry drift and of the session cuts")
      ->check(AtLeast(0))
      ->capture_default_str();
  command
      ->add_option("--fleet-sessions", flags->fleet_sessions,
                   "carmen: cut the log into this many sessions at seeded keyframes, each "
                   "streamed at once as its own robot (ROBOT-s1, ...) with its odometry from "
                   "zero; the summary adds the frames and the inter-robot closures")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  RunsOnline(*command, chosen, flags, &RunReplay);
}

void AddImportCommand(CLI::App& parent, ChosenCommand& chosen) {
  auto flags = std::make_shared<ImportFlags>();
  CLI::App* command = parent.add_subcommand(
      "import",
      "a 2-D g2o/TORO pose graph into a new map: its odometry streamed, its loops proposed");
  AddMapFlag(*command, flags->map);
  command->add_option("FILE", flags->path, "FILE.g2o or FILE.graph")->required();
  command->add_option("--robot", flags->robot, "robot id the keyframes are sent as")
      ->capture_default_str();
  command->add_flag("--quiet", flags->quiet, "no line per closure on stderr");
  command->add_option("--out", flags->out, "PNG of the final map");
  RunsOnline(*command, chosen, flags, &RunImport);
}

}  // namespace loopmap
