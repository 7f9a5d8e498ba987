#include "tools/map_render.h"

#include <algorithm>
#include <limits>

#include "absl/strings/str_format.h"
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"
#include "opencv2/imgproc.hpp"

namespace loopmap {
namespace {

cv::Scalar StateColour(v1::ClosureState state) {
  switch (state) {
    case v1::CLOSURE_STATE_ACCEPTED:
      return {60, 180, 60};  // Green (BGR).
    case v1::CLOSURE_STATE_PENDING:
      return {0, 160, 255};  // Orange.
    case v1::CLOSURE_STATE_REVOKED:
      return {200, 60, 160};  // Purple.
    default:
      return {40, 40, 220};  // Red.
  }
}

}  // namespace

absl::Status RenderMapPng(const FullGraph& graph, const std::vector<v1::Closure>& closures,
                          const MapRenderOptions& options, const std::string& path) {
  double min_x = std::numeric_limits<double>::max(), min_y = min_x;
  double max_x = std::numeric_limits<double>::lowest(), max_y = max_x;
  auto extend = [&](double x, double y) {
    min_x = std::min(min_x, x), max_x = std::max(max_x, x);
    min_y = std::min(min_y, y), max_y = std::max(max_y, y);
  };
  for (const v1::GraphNode& node : graph.nodes) extend(node.pose().x(), node.pose().y());
  for (const Pose2& p : options.ground_truth) extend(p.x, p.y);
  if (graph.nodes.empty()) extend(0, 0);
  const double span = std::max({max_x - min_x, max_y - min_y, 1.0});
  const double scale = (options.size_px - 2 * options.margin_px) / span;
  const int width = static_cast<int>((max_x - min_x) * scale) + 2 * options.margin_px;
  const int height = static_cast<int>((max_y - min_y) * scale) + 2 * options.margin_px + 60;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  // World y up, image rows down.
  auto px = [&](double x, double y) {
    return cv::Point(static_cast<int>(options.margin_px + (x - min_x) * scale),
                     static_cast<int>(height - 60 - options.margin_px - (y - min_y) * scale));
  };
  for (size_t i = 1; i < options.ground_truth.size(); ++i) {
    cv::line(image, px(options.ground_truth[i - 1].x, options.ground_truth[i - 1].y),
             px(options.ground_truth[i].x, options.ground_truth[i].y), {230, 160, 60}, 2,
             cv::LINE_AA);
  }
  auto node_at = [&](int64_t id) -> const v1::GraphNode* {
    if (id < 0 || static_cast<size_t>(id) >= graph.nodes.size()) return nullptr;
    return &graph.nodes[static_cast<size_t>(id)];
  };
  for (const v1::GraphEdge& edge : graph.edges) {
    if (edge.kind() != v1::EDGE_KIND_ODOMETRY) continue;
    const v1::GraphNode* a = node_at(edge.from());
    const v1::GraphNode* b = node_at(edge.to());
    if (a && b) {
      cv::line(image, px(a->pose().x(), a->pose().y()), px(b->pose().x(), b->pose().y()),
               {90, 90, 90}, 1, cv::LINE_AA);
    }
  }
  for (const v1::Closure& closure : closures) {
    const v1::GraphNode* a = node_at(closure.query_node());
    const v1::GraphNode* b = node_at(closure.matched_node());
    if (a && b) {
      // Revisits are usually under a metre apart: ring the revisiting node
      // so the closure stays visible at map scale.
      cv::line(image, px(a->pose().x(), a->pose().y()), px(b->pose().x(), b->pose().y()),
               StateColour(closure.state()), 3, cv::LINE_AA);
      cv::circle(image, px(a->pose().x(), a->pose().y()), 7, StateColour(closure.state()), 2,
                 cv::LINE_AA);
    }
  }
  for (const v1::GraphNode& node : graph.nodes) {
    cv::circle(image, px(node.pose().x(), node.pose().y()), 3, {20, 20, 20}, cv::FILLED,
               cv::LINE_AA);
  }
  const int legend_y = height - 35;
  auto legend = [&](int x, cv::Scalar colour, const std::string& text) {
    cv::line(image, {x, legend_y}, {x + 25, legend_y}, colour, 3);
    cv::putText(image, text, {x + 30, legend_y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1,
                cv::LINE_AA);
  };
  legend(10, {90, 90, 90}, "odometry");
  legend(130, StateColour(v1::CLOSURE_STATE_ACCEPTED), "accepted");
  legend(250, StateColour(v1::CLOSURE_STATE_PENDING), "pending");
  legend(360, StateColour(v1::CLOSURE_STATE_REVOKED), "revoked");
  legend(470, StateColour(v1::CLOSURE_STATE_REJECTED), "rejected");
  if (!options.ground_truth.empty()) legend(580, {230, 160, 60}, "ground truth");
  cv::putText(image,
              absl::StrFormat("%s  version %d, %d nodes, %d closures, 1 m = %.0f px", options.title,
                              graph.version, graph.nodes.size(), closures.size(), scale),
              {10, height - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
  try {
    if (!cv::imwrite(path, image)) {
      return absl::InternalError(absl::StrFormat("cannot write %s", path));
    }
  } catch (const cv::Exception& e) {
    return absl::InvalidArgumentError(absl::StrFormat("cannot write %s: %s", path, e.what()));
  }
  return absl::OkStatus();
}

}  // namespace loopmap
