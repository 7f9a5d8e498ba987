// MeasureStages: the server's per-keyframe work for one workload, stage by
// stage, on one thread and without gRPC, to say where the end-to-end time
// goes. The stages are the ones MapServiceImpl::StreamKeyframes and
// MapSession::ProcessBatch run, called in the same order on the same inputs:
//
//   proto:   parse the wire message, serialize it again for the journal;
//   prepare: FromProto + PrepareKeyframe (validation, image decode, ORB);
//   engine:  ComputeKeyframeEdit + MapState::Apply + the ack, serialized
//            (Haar signature, detection, verification, relaxation);
//   commit:  SqliteMapStore::Commit in batches of `batch` on a fresh file.
//
// What end-to-end server CPU exceeds their sum is gRPC, threads and queues.
#ifndef LOOPMAP_BENCH_INGEST_STAGES_H_
#define LOOPMAP_BENCH_INGEST_STAGES_H_

#include <string>

#include "absl/status/statusor.h"
#include "bench/ingest_workload.h"
#include "storage/sqlite/sqlite_map_store.h"

namespace loopmap::bench {

struct StageCost {
  double cpu_us_per_keyframe = 0.0;   // This thread's CPU time.
  double wall_us_per_keyframe = 0.0;  // Includes waiting for fsync.
};

struct StageCosts {
  int keyframes = 0;
  int batch = 0;
  StageCost proto;
  StageCost prepare;
  StageCost engine;
  StageCost commit;
};

absl::StatusOr<StageCosts> MeasureStages(const Workload& workload, int keyframes, int batch,
                                         const std::string& db_path,
                                         SqliteOptions::Synchronous synchronous);

}  // namespace loopmap::bench

#endif  // LOOPMAP_BENCH_INGEST_STAGES_H_
