// Trajectory error of a map against ground truth, and of raw odometry for
// comparison. Both are expressed in the map's frame (first pose at the origin,
// heading 0), which is how loopmap anchors a robot's first node, so no
// alignment is fitted: a fitted alignment would hide the drift being measured.
// The aligned figures beside them show the error of the shape alone.
#ifndef LOOPMAP_TOOLS_TRAJECTORY_ERROR_H_
#define LOOPMAP_TOOLS_TRAJECTORY_ERROR_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "client/keyframe_log.h"
#include "client/map_client.h"

namespace loopmap {

struct TrajectoryError {
  int compared = 0;            // Nodes with ground truth.
  double odometry_rmse_m = 0;  // Raw odometry vs truth.
  double map_rmse_m = 0;       // Map estimate vs truth.
  double odometry_max_m = 0;
  double map_max_m = 0;
  // The same after the least-squares rigid alignment (rotation + translation)
  // of each trajectory to the truth: the shape error, without the gauge.
  double odometry_aligned_rmse_m = 0;
  double map_aligned_rmse_m = 0;
};

// Matches nodes to rows by seq. Rows without ground truth are skipped.
TrajectoryError ComputeTrajectoryError(const std::vector<KeyframeLogRow>& rows,
                                       const FullGraph& graph);

// Ground truth per node id in the map's frame (empty where unknown).
std::vector<Pose2> GroundTruthByNode(const std::vector<KeyframeLogRow>& rows,
                                     const FullGraph& graph);

// The same, moved by the rigid motion that best fits it to the map's
// estimate: the picture of the shape error the aligned RMSE measures.
std::vector<Pose2> GroundTruthAlignedToMap(const std::vector<KeyframeLogRow>& rows,
                                           const FullGraph& graph);

// How far apart in truth a closure's two keyframes are (nodes matched to
// rows by seq): nullopt when either has no ground truth or is not in `graph`.
class ClosureTruth {
 public:
  ClosureTruth(const std::vector<KeyframeLogRow>& rows, const FullGraph& graph);
  std::optional<double> Distance(const v1::Closure& closure) const;

 private:
  const FullGraph& graph_;
  absl::flat_hash_map<int64_t, const KeyframeLogRow*> by_seq_;
};

}  // namespace loopmap

#endif  // LOOPMAP_TOOLS_TRAJECTORY_ERROR_H_
