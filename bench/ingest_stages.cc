#include "bench/ingest_stages.h"

#include <time.h>

#include <chrono>
#include <span>
#include <vector>

#include "absl/strings/str_format.h"
#include "base/clock.h"
#include "core/engine/engine_options.h"
#include "core/engine/keyframe_processor.h"
#include "core/engine/map_state.h"
#include "core/engine/prepare_keyframe.h"
#include "server/proto_convert.h"

namespace loopmap::bench {
namespace {

// Accumulates one stage's thread CPU and wall time over many short spans.
class StageTimer {
 public:
  void Begin() {
    cpu_start_ = ThreadCpuSeconds();
    wall_start_ = std::chrono::steady_clock::now();
  }
  void End() {
    cpu_s_ += ThreadCpuSeconds() - cpu_start_;
    wall_s_ +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  }
  StageCost PerKeyframe(int keyframes) const {
    return {1e6 * cpu_s_ / keyframes, 1e6 * wall_s_ / keyframes};
  }

 private:
  static double ThreadCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  }
  double cpu_start_ = 0.0;
  std::chrono::steady_clock::time_point wall_start_;
  double cpu_s_ = 0.0;
  double wall_s_ = 0.0;
};

}  // namespace

absl::StatusOr<StageCosts> MeasureStages(const Workload& workload, int keyframes, int batch,
                                         const std::string& db_path,
                                         SqliteOptions::Synchronous synchronous) {
  SystemClock clock;
  SqliteOptions store_options;
  store_options.clock = &clock;
  store_options.synchronous = synchronous;
  absl::StatusOr<std::unique_ptr<SqliteMapStore>> store =
      SqliteMapStore::Open(db_path, store_options);
  if (!store.ok()) return store.status();
  absl::StatusOr<MapRecord> map = (*store)->CreateMap("stages", "");
  if (!map.ok()) return map.status();
  const EngineOptions options;
  MapState state(map->id, map->name, options.haar.weight_set);

  StageTimer proto, prepare, engine, commit;
  std::vector<JournaledEdit> pending;
  auto flush = [&]() -> absl::Status {
    commit.Begin();
    absl::Status status = (*store)->Commit(map->id, pending);
    commit.End();
    pending.clear();
    return status;
  };
  v1::Keyframe sent;
  for (int seq = 0; seq < keyframes; ++seq) {
    sent.Clear();
    workload.Fill(map->name, seq, &sent);
    const std::string wire = sent.SerializeAsString();

    proto.Begin();
    v1::Keyframe keyframe;
    if (!keyframe.ParseFromString(wire)) return absl::InternalError("keyframe does not parse");
    std::string input_bytes = keyframe.SerializeAsString();
    proto.End();

    prepare.Begin();
    absl::StatusOr<PreparedKeyframe> prepared = PrepareKeyframe(FromProto(keyframe), options);
    prepare.End();
    if (!prepared.ok()) return prepared.status();

    engine.Begin();
    absl::StatusOr<ComputedEdit> computed =
        ComputeKeyframeEdit(state, *prepared, options, clock.NowMicros());
    if (!computed.ok()) return computed.status();
    state.Apply(computed->edit, TakeDescriptors(*computed, *prepared));
    KeyframeOutcome outcome;
    const GraphNode& node =
        state.graph().nodes[static_cast<size_t>(computed->edit.node.id.value())];
    outcome.T_world_node = node.T_world_node;
    outcome.variance = node.variance;
    outcome.edit = std::move(computed->edit);
    const v1::KeyframeResult result = ToProto(outcome);
    JournaledEdit journaled;
    journaled.journal = {prepared->input.robot_id,   seq,
                         prepared->input.stamp,      std::move(input_bytes),
                         result.SerializeAsString(), std::nullopt};
    journaled.edit = std::move(outcome.edit);
    pending.push_back(std::move(journaled));
    engine.End();

    if (static_cast<int>(pending.size()) == batch) {
      if (absl::Status status = flush(); !status.ok()) return status;
    }
  }
  if (!pending.empty()) {
    if (absl::Status status = flush(); !status.ok()) return status;
  }
  StageCosts costs;
  costs.keyframes = keyframes;
  costs.batch = batch;
  costs.proto = proto.PerKeyframe(keyframes);
  costs.prepare = prepare.PerKeyframe(keyframes);
  costs.engine = engine.PerKeyframe(keyframes);
  costs.commit = commit.PerKeyframe(keyframes);
  return costs;
}

}  // namespace loopmap::bench
