#include "tools/sim_report.h"

#include <algorithm>
#include <map>

namespace loopmap {

std::vector<double> StretchesBetween(std::vector<double> closed_at_m, double total_m) {
  std::sort(closed_at_m.begin(), closed_at_m.end());
  std::vector<double> stretches;
  double last = 0.0;
  for (double at : closed_at_m) {
    stretches.push_back(at - last);
    last = at;
  }
  stretches.push_back(std::max(0.0, total_m - last));
  return stretches;
}

SimRunReport JudgeSimRun(const sim::ClosedLoopRecord& record, const FullGraph& graph,
                         const std::vector<v1::Closure>& closures, const std::string& robot_id,
                         const SimReportOptions& options) {
  SimRunReport report;
  std::map<int64_t, const sim::ClosedLoopStep*> step_by_seq, step_by_node;
  std::vector<KeyframeLogRow> rows;
  for (const sim::ClosedLoopStep& step : record.steps) {
    step_by_seq[step.seq] = &step;
    rows.push_back({step.seq, 0.0, step.T_odom_robot, "", "", "", step.T_world_robot});
    report.restorations += step.ack.has_revocation();
    report.max_reach_m = std::max(report.max_reach_m,
                                  Distance(step.T_world_robot, record.steps.front().T_world_robot));
    report.validation_keyframes +=
        step.ack.navigation().mode() == v1::NAVIGATION_MODE_ACTIVE_VALIDATION;
  }
  for (const v1::GraphNode& node : graph.nodes) {
    auto it = step_by_seq.find(node.seq());
    if (node.robot_id() == robot_id && it != step_by_seq.end())
      step_by_node[node.id()] = it->second;
  }
  std::vector<double> closed_at_m;
  for (const v1::Closure& c : closures) {
    auto q = step_by_node.find(c.query_node());
    auto m = step_by_node.find(c.matched_node());
    if (q == step_by_node.end() || m == step_by_node.end()) continue;
    JudgedClosure judged{c, q->second->T_world_robot, m->second->T_world_robot};
    judged.true_distance_m = Distance(judged.T_world_query, judged.T_world_matched);
    judged.false_closure = judged.true_distance_m > options.false_closure_m;
    const bool accepted = c.state() == v1::CLOSURE_STATE_ACCEPTED;
    const bool pending = c.state() == v1::CLOSURE_STATE_PENDING;
    const bool revoked = c.state() == v1::CLOSURE_STATE_REVOKED;
    report.accepted += accepted;
    report.pending += pending;
    report.revoked += revoked;
    if (accepted || pending || revoked) report.false_proposed += judged.false_closure;
    report.false_left += (accepted || pending) && judged.false_closure;
    report.false_revoked += revoked && judged.false_closure;
    report.true_revoked += revoked && !judged.false_closure;
    if (accepted) closed_at_m.push_back(q->second->distance_m);
    report.closures.push_back(std::move(judged));
  }
  const double total_m = record.steps.empty() ? 0.0 : record.steps.back().distance_m;
  report.stretches_m = StretchesBetween(std::move(closed_at_m), total_m);
  report.max_stretch_m = *std::max_element(report.stretches_m.begin(), report.stretches_m.end());
  const auto under = std::count_if(report.stretches_m.begin(), report.stretches_m.end(),
                                   [&](double s) { return s < options.max_travel_m; });
  report.stretches_under_max_travel = static_cast<double>(under) / report.stretches_m.size();
  report.error = ComputeTrajectoryError(rows, graph);
  return report;
}

}  // namespace loopmap
