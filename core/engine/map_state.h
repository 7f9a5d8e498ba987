// MapState: the map's in-memory state as its single writer holds it: the pose
// graph, node records, appearance index, features and per-robot odometry
// tracks. It changes only by Apply()ing a computed edit (the writer applies
// it before its batch commits, so the next keyframe of the batch sees it), by
// Rewind()ing to a restoration point, or at start by Restore*() from storage;
// so it equals what the store holds plus the edits of the batch being
// committed, and a failed commit leaves it ahead (the session then latches).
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
#include "core/detection/bayes_loop_filter.h"
#include "core/engine/incremental_backend.h"
#include "core/engine/keyframe_input.h"
#include "core/graph/pose_graph.h"
#include "core/map_edit.h"
#include "core/planning/loop_closing_planner.h"
#include "core/verification/image_features.h"

namespace loopmap {

// Where a robot's odometry chain ends.
struct RobotTrack {
  int64_t last_seq = -1;
  NodeId last_node;
  Pose2 last_T_odom_robot;
  PlannerState planner;  // Where active loop closing stands for this robot.
  // The probabilistic framework's belief (LoopFramework::kBayes). Not
  // persisted: after a restart it starts again from "new place".
  BayesLoopFilter belief;
};

// The in-memory map as it was at `version`, kept while a closure is pending
// so that invalidating it (paper §5.3) rewinds memory without reloading the
// map: O(nodes) to take (the poses are copied) and to rewind, with no I/O.
struct RestorationPoint {
  VersionId version;
  size_t node_count = 0;
  size_t edge_count = 0;
  size_t closure_count = 0;
  size_t haar_count = 0;
  std::vector<GraphNode> poses;  // graph().nodes at `version`.
  absl::flat_hash_map<std::string, RobotTrack> robots;
};

class MapState {
 public:
  MapState(MapId id, std::string name, HaarWeightSet weight_set = HaarWeightSet::kScanned);

  MapId id() const { return id_; }
  const std::string& name() const { return name_; }
  VersionId head() const { return head_; }
  const PoseGraph& graph() const { return graph_; }
  // Bumped by every Rewind: a graph of another epoch is not an extension of
  // this one even when it has more nodes and edges.
  uint64_t graph_epoch() const { return graph_epoch_; }
  // The incremental backend's smoother for this graph, created on first use
  // with `options`. A cache, not state: it is mutable so that the const write
  // path (ComputeKeyframeEdit) can keep it between keyframes, and it checks
  // that it mirrors graph() before every use (incremental_backend.h).
  IncrementalBackend& incremental_backend(const IncrementalBackendOptions& options) const;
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
  void SetBelief(const std::string& robot_id, const BayesLoopFilter& belief);
  // The node's odometry neighbours: the robot's keyframes just before and
  // after it (invalid when there is none).
  NodeId previous_of(NodeId id) const { return previous_[static_cast<size_t>(id.value())]; }
  NodeId next_of(NodeId id) const { return next_[static_cast<size_t>(id.value())]; }
  const std::vector<ClosureRecord>& closures() const { return closures_; }
  // The node whose keyframe stamp is nearest `stamp`, within `tolerance`
  // seconds. O(N): proposals by stamp are rare next to keyframes.
  std::optional<NodeId> NodeAtStamp(double stamp, double tolerance) const;
  NodeId next_node_id() const { return NodeId(static_cast<int64_t>(nodes_.size())); }
  ClosureId next_closure_id() const {
    return ClosureId(static_cast<int64_t>(closures_.size()) + 1);
  }
  // Versions are numbered after every version ever written, abandoned ones
  // included, so a replay never reuses a number.
  VersionId next_version() const {
    return VersionId(last_version_.valid() ? last_version_.value() + 1 : 1);
  }
  // NOT_FOUND-free lookup: nullptr for an unknown id.
  const ClosureRecord* closure(ClosureId id) const;

  // The state at the head, for a later Rewind().
  RestorationPoint MakeRestorationPoint() const;
  // Back to `point` (which must be an ancestor of the head). Closure records
  // are history and stay (their states change by ClosureStateChange), unless
  // `drop_later_closures`: for closures that were never persisted. The scan
  // and bag-of-words indexes keep the later nodes' entries: a replay re-creates
  // the same nodes from the same inputs, whose scans and features (unlike
  // panorama signatures) do not depend on the map, and detection never
  // considers a node at or after the query.
  // The point is consumed: its poses are moved in, not copied.
  void Rewind(RestorationPoint&& point, bool drop_later_closures);
  void ApplyClosureChange(const ClosureStateChange& change);
  // An edit without a node (an operator's approval): `version` becomes the
  // head, the graph is unchanged.
  void ApplyClosureDecision(const VersionRecord& version, const ClosureStateChange& change) {
    ApplyClosureChange(change);
    head_ = version.id;
    last_version_ = version.id;
  }
  // Panorama signatures held by the first `node_count` nodes (their slots in
  // the Haar index), for a restoration point built from storage.
  size_t haar_count_at(size_t node_count) const {
    return node_count == 0 ? 0 : haar_after_[node_count - 1];
  }

  const ScanContextIndex& scan_index() const { return scan_index_; }
  const BowVocabulary& vocabulary() const { return vocabulary_; }
  const BowIndex& bow_index() const { return bow_index_; }
  const LaserPoints* scan_points(NodeId id) const;
  // The node's panorama depth, or null when it has none.
  const std::vector<float>* depth(NodeId id) const;

  // Applies a computed edit. The descriptors are the prepared keyframe's,
  // moved in so the indexes need not decode what was just encoded.
  void Apply(const KeyframeEdit& edit, NodeDescriptors descriptors);

  // Rebuilding from storage at start; nodes must come in id order.
  void RestoreNode(const NodeRecord& record, NodeDescriptors descriptors);
  void RestoreEdge(const GraphEdge& edge) { graph_.edges.push_back(edge); }
  void RestoreClosure(const ClosureRecord& closure) { closures_.push_back(closure); }
  void RestoreHead(VersionId head, VersionId last_version) {
    head_ = head;
    last_version_ = last_version.valid() ? last_version : head;
  }

 private:
  void AddNode(const NodeRecord& record, NodeDescriptors descriptors);

  MapId id_;
  std::string name_;
  VersionId head_;
  VersionId last_version_;
  PoseGraph graph_;
  uint64_t graph_epoch_ = 0;
  mutable std::optional<IncrementalBackend> incremental_backend_;  // Copies are cold.
  // Nodes below this id are in the scan and BoW indexes (see Rewind).
  int64_t indexed_until_ = 0;
  std::vector<NodeRecord> nodes_;
  std::vector<double> travelled_;
  std::vector<NodeId> previous_;  // Same robot's keyframe before, by node.
  std::vector<NodeId> next_;      // ... and after.
  // Shared so copies of features handed to verification stay cheap.
  std::vector<std::shared_ptr<const ImageFeatures>> features_;
  HaarIndex haar_;
  std::vector<uint32_t> haar_after_;  // haar_.size() once node i was added.
  ScanContextIndex scan_index_;
  BowVocabulary vocabulary_;
  BowIndex bow_index_;
  std::vector<std::shared_ptr<const LaserPoints>> scan_points_;
  std::vector<std::shared_ptr<const std::vector<float>>> depth_;
  absl::flat_hash_map<std::string, RobotTrack> robots_;
  std::vector<ClosureRecord> closures_;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_MAP_STATE_H_
