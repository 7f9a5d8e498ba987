// IncrementalBackend: the map's iSAM2-style smoother (incremental_smoother.h)
// kept from one closure to the next, so that correcting the graph after a
// closure re-eliminates only the part of it the closure touches instead of
// solving the whole graph again (GraphBackend::kIncremental).
//
// The smoother mirrors MapState's graph without owning it: it holds the graph
// of one epoch (MapState::graph_epoch(), bumped by every rewind) up to some
// node and edge count, with estimates equal to the map's poses. Solve first
// brings it up to the map (the nodes and edges added since, which odometry
// placed consistently with the estimate) and then adds the edit's node and
// edges. When the mirror does not hold (another epoch, fewer nodes or edges
// than the smoother has, or a pose the smoother did not compute) it is rebuilt
// from the graph in one update, which costs about one batch elimination.
// Every node no odometry edge leads into (a robot's first node) is an anchor,
// fixed where the map has it, as the batch backend fixes it.
//
// What the caller must tell it: an edit it solved for and then does not apply
// as solved (the closure quarantined, the edit dropped) leaves the smoother
// ahead of the map; Solve notices that by the edge count at the latest, and
// Invalidate says it at once.
//
// The estimate after an update is iSAM2's, one Gauss-Newton step from the
// linearization points, not the converged optimum the Ceres backend returns:
// the difference is bounded by the relinearization thresholds (those of
// ServerSmootherOptions below) and shrinks over the following updates.
//
// Thread-safety: none; the map's single writer uses it. Copies are cold.
#ifndef LOOPMAP_CORE_ENGINE_INCREMENTAL_BACKEND_H_
#define LOOPMAP_CORE_ENGINE_INCREMENTAL_BACKEND_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/graph/optimizer/incremental_smoother.h"
#include "core/graph/pose_graph.h"

namespace loopmap {

struct IncrementalBackendOptions {
  IncrementalSmootherOptions smoother = ServerSmootherOptions();

  static IncrementalSmootherOptions ServerSmootherOptions() {
    IncrementalSmootherOptions options;
    options.relinearize_translation = 0.01;
    options.relinearize_rotation = 0.01;
    return options;
  }
  // Default 10. After the closure's update, updates with nothing new (each
  // relinearizing the variables whose delta passed the thresholds, within
  // the budget) until none is left, at most this many: Gauss-Newton
  // iterations on what moved. The estimate is published at once, and one
  // step from a linearization point metres off is not the optimum: on the
  // aliased-near world (seed 3) the first closure moved the robot 2.00 m
  // instead of the converged 0.89 m, the robot was sent elsewhere to
  // validate it, and the run diverged from the Ceres backend's. 0 publishes
  // iSAM2's single step.
  int max_settle_updates = 10;
  // Default 400. The settle updates stop, too, once they have re-eliminated
  // this many variables in all (0: no limit); what is left waits for the next
  // closures' updates. A work bound rather than a clock keeps the map
  // deterministic. Larger bounds gain little at the median and cost a long
  // p99 tail, spent in M3500's large late corrections, when most of the
  // graph passes the thresholds for many closures in a row, and the final
  // chi2 does not change (bench/server_backend_bench --settle-variables N:
  // time per closure through the server's write path, and the chi2 of the
  // file's edges at the end).
  int max_settle_variables = 400;
  // Default true. Settling cut short by the two bounds above goes on at the
  // map's next keyframes, closure or not, within the same bounds each time,
  // until an update finds nothing to relinearize (Unsettled): the solve is
  // interrupted, not abandoned, and each step is published as the version
  // of the keyframe that paid for it. False leaves the rest for the next
  // closure's update.
  bool resume_settling = true;

  absl::Status Validate() const;
};

struct IncrementalSolve {
  // The estimate of every node of the graph and then of the new node.
  std::vector<Pose2> poses;
  bool rebuilt = false;             // The smoother was rebuilt from the whole graph.
  IncrementalUpdateSummary update;  // The closure's own update.
  int settle_updates = 0;           // Updates after it (max_settle_updates).
  int settle_variables = 0;         // Variables they re-eliminated.
  int relinearized = 0;             // Variables relinearized, all updates.
  // The settle updates stopped at a bound with work left (Unsettled).
  bool unsettled = false;
};

class IncrementalBackend {
 public:
  explicit IncrementalBackend(const IncrementalBackendOptions& options = {}) : options_(options) {}
  // A copy is cold: it rebuilds on first use (a map copied for a dry run
  // must neither share nor pay to copy the original's smoother).
  IncrementalBackend(const IncrementalBackend& other) : options_(other.options_) {}
  IncrementalBackend& operator=(const IncrementalBackend& other) {
    options_ = other.options_;
    smoother_.reset();
    return *this;
  }
  IncrementalBackend(IncrementalBackend&&) = default;
  IncrementalBackend& operator=(IncrementalBackend&&) = default;

  // The graph's poses after adding node graph.nodes.size() at `new_node` and
  // `new_edges` (its odometry edge and the closure's loop edge), which name
  // only existing nodes and the new one. `epoch` is the graph's
  // MapState::graph_epoch(). INVALID_ARGUMENT for bad edges (named by the
  // smoother); INTERNAL for a numerical breakdown. Either way the smoother is
  // dropped and the next Solve rebuilds it.
  absl::StatusOr<IncrementalSolve> Solve(const PoseGraph& graph, uint64_t epoch,
                                         const Pose2& new_node,
                                         const std::vector<GraphEdge>& new_edges);

  // The last Solve's edit will not be applied as solved.
  void Invalidate() { smoother_.reset(); }

  // Whether the last Solve's settling stopped at a bound with work left
  // while the smoother still mirrors `graph`, and resume_settling is on:
  // the next keyframe's Solve, even one with only its odometry edge, goes on
  // with it. O(1) when settled, O(nodes) otherwise (the mirror check).
  bool Unsettled(const PoseGraph& graph, uint64_t epoch) const {
    return options_.resume_settling && unsettled_ && Mirrors(graph, epoch);
  }

  // Rebuilds so far (the first Solve of an epoch included), for diagnostics.
  int64_t rebuilds() const { return rebuilds_; }

 private:
  // Whether the smoother holds the first nodes_/edges_ of `graph` at its poses.
  bool Mirrors(const PoseGraph& graph, uint64_t epoch) const;

  IncrementalBackendOptions options_;
  std::optional<IncrementalSmoother> smoother_;
  uint64_t epoch_ = 0;
  size_t edges_ = 0;        // Graph edges the smoother holds (nodes: num_nodes()).
  bool unsettled_ = false;  // The last Solve's IncrementalSolve::unsettled.
  int64_t rebuilds_ = 0;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_INCREMENTAL_BACKEND_H_
