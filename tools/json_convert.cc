#include "tools/json_convert.h"

#include <iostream>

namespace loopmap {

const char* StateName(v1::ClosureState state) {
  switch (state) {
    case v1::CLOSURE_STATE_CANDIDATE:
      return "candidate";
    case v1::CLOSURE_STATE_REJECTED:
      return "rejected";
    case v1::CLOSURE_STATE_PENDING:
      return "pending";
    case v1::CLOSURE_STATE_ACCEPTED:
      return "accepted";
    case v1::CLOSURE_STATE_REVOKED:
      return "revoked";
    default:
      return "unspecified";
  }
}

void PrintJson(const nlohmann::json& json) { std::cout << json.dump(2) << "\n"; }

nlohmann::json ToJson(const v1::Pose2D& pose) {
  return {{"x", pose.x()}, {"y", pose.y()}, {"theta", pose.theta()}};
}

nlohmann::json ToJson(const v1::MapInfo& map) {
  return {{"name", map.name()},
          {"created_micros", map.created_micros()},
          {"node_count", map.node_count()},
          {"head_version", map.head_version()},
          {"closure_count", map.closure_count()}};
}

nlohmann::json ToJson(const v1::TokenInfo& token) {
  return {{"name", token.name()},
          {"role", token.role()},
          {"map", token.map()},
          {"created_micros", token.created_micros()},
          {"expires_micros", token.expires_micros()},
          {"revoked_micros", token.revoked_micros()}};
}

nlohmann::json ToJson(const v1::GraphNode& node) {
  return {{"id", node.id()},
          {"robot_id", node.robot_id()},
          {"seq", node.seq()},
          {"stamp", node.stamp()},
          {"pose", ToJson(node.pose())},
          {"variance", node.variance()},
          {"created_version", node.created_version()}};
}

nlohmann::json ToJson(const v1::GraphEdge& edge) {
  nlohmann::json json = {{"from", edge.from()},
                         {"to", edge.to()},
                         {"kind", edge.kind() == v1::EDGE_KIND_LOOP ? "loop" : "odometry"},
                         {"measurement", ToJson(edge.measurement())},
                         {"variance", edge.variance()},
                         {"theta_sigma", edge.theta_sigma()}};
  if (edge.information_size() > 0) {
    json["information"] = std::vector<double>(edge.information().begin(), edge.information().end());
  }
  return json;
}

nlohmann::json ToJson(const v1::Closure& closure) {
  return {
      {"id", closure.id()},
      {"query_node", closure.query_node()},
      {"matched_node", closure.matched_node()},
      {"state", StateName(closure.state())},
      {"scores",
       {{"appearance", closure.appearance_score()},
        {"distance_m", closure.distance_m()},
        {"matches", closure.matches()},
        {"inliers", closure.inliers()}}},
      {"relative_pose", ToJson(closure.relative_pose())},
      {"covariance", std::vector<double>(closure.covariance().begin(), closure.covariance().end())},
      {"method", closure.method()},
      {"detector", closure.detector()},
      {"reason", closure.reason()},
      {"created_version", closure.created_version()}};
}

nlohmann::json ToJson(const v1::CandidateAuditRecord& audit) {
  nlohmann::json thresholds = nlohmann::json::parse(audit.thresholds(), nullptr, false);
  if (thresholds.is_discarded()) thresholds = audit.thresholds();
  return {{"query_node", audit.query_node()}, {"candidate_node", audit.candidate_node()},
          {"stage", audit.stage()},           {"outcome", audit.outcome()},
          {"reason", audit.reason()},         {"appearance_score", audit.appearance_score()},
          {"distance_m", audit.distance_m()}, {"variance_m", audit.variance_m()},
          {"matches", audit.matches()},       {"inliers", audit.inliers()},
          {"thresholds", thresholds}};
}

nlohmann::json ToJson(const v1::VersionInfo& version) {
  return {{"version", version.version()}, {"parent", version.parent()},
          {"cause", version.cause()},     {"created_micros", version.created_micros()},
          {"state", version.state()},     {"abandoned_reason", version.abandoned_reason()}};
}

}  // namespace loopmap
