#include "core/engine/map_state.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace loopmap {

MapState::MapState(MapId id, std::string name, HaarWeightSet weight_set)
    : id_(id), name_(std::move(name)), haar_(weight_set) {}

const ImageFeatures* MapState::features(NodeId id) const {
  if (!id.valid() || static_cast<size_t>(id.value()) >= features_.size()) return nullptr;
  return features_[static_cast<size_t>(id.value())].get();
}

std::optional<NodeId> MapState::NodeAtStamp(double stamp, double tolerance) const {
  std::optional<NodeId> best;
  double best_gap = tolerance;
  for (const NodeRecord& node : nodes_) {
    const double gap = std::abs(node.stamp - stamp);
    if (gap <= best_gap) {
      best_gap = gap;
      best = node.id;
    }
  }
  return best;
}

std::vector<std::string> MapState::robot_ids() const {
  std::vector<std::string> ids;
  for (const auto& [id, track] : robots_) ids.push_back(id);
  return ids;
}

void MapState::SetBelief(const std::string& robot_id, const BayesLoopFilter& belief) {
  auto it = robots_.find(robot_id);
  if (it != robots_.end()) it->second.belief = belief;
}

void MapState::SetPlannerState(const std::string& robot_id, const PlannerState& planner) {
  auto it = robots_.find(robot_id);
  if (it != robots_.end()) it->second.planner = planner;
}

const RobotTrack* MapState::robot(const std::string& robot_id) const {
  auto it = robots_.find(robot_id);
  return it == robots_.end() ? nullptr : &it->second;
}

const std::vector<float>* MapState::depth(NodeId id) const {
  if (!id.valid() || static_cast<size_t>(id.value()) >= depth_.size()) return nullptr;
  return depth_[static_cast<size_t>(id.value())].get();
}

const LaserPoints* MapState::scan_points(NodeId id) const {
  if (!id.valid() || static_cast<size_t>(id.value()) >= scan_points_.size()) return nullptr;
  return scan_points_[static_cast<size_t>(id.value())].get();
}

void MapState::AddNode(const NodeRecord& record, NodeDescriptors descriptors) {
  RobotTrack& track = robots_[record.robot_id];
  double travelled = 0.0;
  if (track.last_node.valid()) {
    travelled = travelled_[static_cast<size_t>(track.last_node.value())] +
                Distance(track.last_T_odom_robot, record.T_odom_robot);
  }
  previous_.push_back(track.last_node);
  next_.push_back(NodeId());
  if (track.last_node.valid()) next_[static_cast<size_t>(track.last_node.value())] = record.id;
  track.last_seq = record.seq;
  track.last_node = record.id;
  track.last_T_odom_robot = record.T_odom_robot;

  nodes_.push_back(record);
  travelled_.push_back(travelled);
  graph_.nodes.push_back({record.id, record.T_world_node, record.variance});
  // A replayed node's scan and BoW entries survived the rewind (same input,
  // same descriptors); adding them again would count the node twice.
  const bool indexed = record.id.value() < indexed_until_;
  indexed_until_ = std::max(indexed_until_, record.id.value() + 1);
  if (!indexed && descriptors.bag_of_words && descriptors.features &&
      descriptors.features->kind == DescriptorKind::kOrb) {
    absl::StatusOr<std::vector<BowWordId>> words =
        vocabulary_.QuantizeAndGrow(descriptors.features->descriptors);
    // Features were validated when extracted or decoded; a failure here is a bug.
    if (words.ok()) bow_index_.Add(record.id, MakeBowBag(*words));
  }
  features_.push_back(descriptors.features
                          ? std::make_shared<const ImageFeatures>(*std::move(descriptors.features))
                          : nullptr);
  if (descriptors.signature) haar_.Add(record.id, *descriptors.signature);
  haar_after_.push_back(static_cast<uint32_t>(haar_.size()));
  scan_points_.push_back(descriptors.scan_points ? std::make_shared<const LaserPoints>(
                                                       *std::move(descriptors.scan_points))
                                                 : nullptr);
  depth_.push_back(descriptors.depth.empty()
                       ? nullptr
                       : std::make_shared<const std::vector<float>>(std::move(descriptors.depth)));
  if (!indexed && descriptors.scan_context) {
    scan_index_.Add(record.id, *std::move(descriptors.scan_context));
  }
}

void MapState::Apply(const KeyframeEdit& edit, NodeDescriptors descriptors) {
  AddNode(edit.node, std::move(descriptors));
  for (const GraphEdge* edge : EdgesOf(edit)) graph_.edges.push_back(*edge);
  for (const ClosureRecord* closure : ClosuresOf(edit)) closures_.push_back(*closure);
  for (const ClosureStateChange& change : edit.closure_changes) ApplyClosureChange(change);
  for (const PoseUpdate& update : edit.pose_updates) {
    GraphNode& node = graph_.nodes[static_cast<size_t>(update.node.value())];
    node.T_world_node = update.T_world_node;
    node.variance = update.variance;
  }
  head_ = edit.version.id;
  last_version_ = edit.version.id;
}

const ClosureRecord* MapState::closure(ClosureId id) const {
  if (!id.valid() || id.value() < 1 || static_cast<size_t>(id.value()) > closures_.size()) {
    return nullptr;
  }
  return &closures_[static_cast<size_t>(id.value() - 1)];
}

void MapState::ApplyClosureChange(const ClosureStateChange& change) {
  if (const ClosureRecord* found = closure(change.closure); found != nullptr) {
    ClosureRecord& record = closures_[static_cast<size_t>(change.closure.value() - 1)];
    record.state = change.to;
    record.reason = change.reason;
  }
}

RestorationPoint MapState::MakeRestorationPoint() const {
  RestorationPoint point{head_, nodes_.size(), graph_.edges.size(), closures_.size(), haar_.size(),
                         {},    robots_};
  // The poses are moved back in by Rewind and the replay appends to them:
  // room for that now, or the first replayed node copies the whole vector.
  point.poses.reserve(graph_.nodes.capacity());
  point.poses.assign(graph_.nodes.begin(), graph_.nodes.end());
  return point;
}

IncrementalBackend& MapState::incremental_backend(const IncrementalBackendOptions& options) const {
  if (!incremental_backend_) incremental_backend_.emplace(options);
  return *incremental_backend_;
}

void MapState::Rewind(RestorationPoint&& point, bool drop_later_closures) {
  ++graph_epoch_;
  for (size_t i = point.node_count; i < nodes_.size(); ++i) {
    // A kept node whose successor goes is a robot's last node again.
    const NodeId previous = previous_[i];
    if (previous.valid() && static_cast<size_t>(previous.value()) < point.node_count) {
      next_[static_cast<size_t>(previous.value())] = NodeId();
    }
  }
  nodes_.resize(point.node_count);
  travelled_.resize(point.node_count);
  previous_.resize(point.node_count);
  next_.resize(point.node_count);
  features_.resize(point.node_count);
  scan_points_.resize(point.node_count);
  depth_.resize(point.node_count);
  graph_.nodes = std::move(point.poses);
  graph_.edges.resize(point.edge_count);
  haar_.Truncate(point.haar_count);
  haar_after_.resize(point.node_count);
  robots_ = std::move(point.robots);
  if (drop_later_closures) closures_.resize(point.closure_count);
  head_ = point.version;
}

void MapState::RestoreNode(const NodeRecord& record, NodeDescriptors descriptors) {
  AddNode(record, std::move(descriptors));
}

}  // namespace loopmap
