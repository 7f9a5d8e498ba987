// MapState: the map's in-memory state as its single writer holds it: the pose
// graph, node records, appearance index, features and per-robot odometry
// tracks. It changes only by Apply()ing an edit that has been persisted (or,
// at start, by Restore*() from storage), so it always equals what the store
// holds plus the edits of the batch being committed.
//
// Thread-safety: none. The owning session serialises all access.
#ifndef LOOPMAP_CORE_ENGINE_MAP_STATE_H_
#define LOOPMAP_CORE_ENGINE_MAP_STATE_H_

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "base/strong_id.h"
#include "core/appearance/bow/bow_index.h"
#include "core/appearance/bow/bow_vocabulary.h"
#include "core/appearance/haar_index.h"
#include "core/appearance/laser/scan_context_index.h"
#include "core/engine/keyframe_input.h"
#include "core/graph/pose_graph.h"
#include "core/planning/loop_closing_planner.h"
#include "core/map_edit.h"
#include "core/verification/image_features.h"

namespace loopmap {

// Where a robot's odometry chain ends.
struct RobotTrack {
  int64_t last_seq = -1;
  NodeId last_node;
  Pose2 last_T_odom_robot;
  PlannerState planner;  // Where active loop closing stands for this robot.
};

class MapState {
 public:
  MapState(MapId id, std::string name, HaarWeightSet weight_set = HaarWeightSet::kScanned);

  MapId id() const { return id_; }
  const std::string& name() const { return name_; }
  VersionId head() const { return head_; }
  const PoseGraph& graph() const { return graph_; }
  const NodeRecord& node(NodeId id) const { return nodes_[static_cast<size_t>(id.value())]; }
  size_t node_count() const { return nodes_.size(); }
  const HaarIndex& haar() const { return haar_; }
  const ImageFeatures* features(NodeId id) const;
  // Distance the node's robot had travelled (odometry) when it was created.
  double travelled(NodeId id) const { return travelled_[static_cast<size_t>(id.value())]; }
  const RobotTrack* robot(const std::string& robot_id) const;
  std::vector<std::string> robot_ids() const;
  // The planner's state is decided after an edit is applied (it depends on
  // the corrected graph) and restored from the last ack at start.
  void SetPlannerState(const std::string& robot_id, const PlannerState& planner);
  const std::vector<ClosureRecord>& closures() const { return closures_; }
  // The node whose keyframe stamp is nearest `stamp`, within `tolerance`
  // seconds. O(N): proposals by stamp are rare next to keyframes.
  std::optional<NodeId> NodeAtStamp(double stamp, double tolerance) const;
  NodeId next_node_id() const { return NodeId(static_cast<int64_t>(nodes_.size())); }
  ClosureId next_closure_id() const { return ClosureId(static_cast<int64_t>(closures_.size()) + 1); }
  VersionId next_version() const { return VersionId(head_.valid() ? head_.value() + 1 : 1); }

  const ScanContextIndex& scan_index() const { return scan_index_; }
  const BowVocabulary& vocabulary() const { return vocabulary_; }
  const BowIndex& bow_index() const { return bow_index_; }
  const LaserPoints* scan_points(NodeId id) const;

  // Applies a persisted edit. The descriptors are the prepared keyframe's,
  // moved in so the indexes need not decode what was just encoded.
  void Apply(const KeyframeEdit& edit, NodeDescriptors descriptors);

  // Rebuilding from storage at start; nodes must come in id order.
  void RestoreNode(const NodeRecord& record, NodeDescriptors descriptors);
  void RestoreEdge(const GraphEdge& edge) { graph_.edges.push_back(edge); }
  void RestoreClosure(const ClosureRecord& closure) { closures_.push_back(closure); }
  void RestoreHead(VersionId head) { head_ = head; }

 private:
  void AddNode(const NodeRecord& record, NodeDescriptors descriptors);

  MapId id_;
  std::string name_;
  VersionId head_;
  PoseGraph graph_;
  std::vector<NodeRecord> nodes_;
  std::vector<double> travelled_;
  // Shared so copies of features handed to verification stay cheap.
  std::vector<std::shared_ptr<const ImageFeatures>> features_;
  HaarIndex haar_;
  ScanContextIndex scan_index_;
  BowVocabulary vocabulary_;
  BowIndex bow_index_;
  std::vector<std::shared_ptr<const LaserPoints>> scan_points_;
  absl::flat_hash_map<std::string, RobotTrack> robots_;
  std::vector<ClosureRecord> closures_;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_MAP_STATE_H_
