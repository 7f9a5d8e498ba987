// RenderMap: a top-down picture of a map: odometry edges, nodes, loop
// closures coloured by state, and optionally the ground-truth trajectory.
#ifndef LOOPMAP_TOOLS_MAP_RENDER_H_
#define LOOPMAP_TOOLS_MAP_RENDER_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/map_client.h"
#include "core/types.h"

namespace loopmap {

struct MapRenderOptions {
  int size_px = 1000;       // Longer side of the picture.
  int margin_px = 40;
  std::string title;
  // Ground truth positions per node id (empty: none drawn). Drawn in the
  // map's frame: truth is expressed relative to the first true pose.
  std::vector<Pose2> ground_truth;
};

// Writes a PNG; the legend names the colours.
absl::Status RenderMapPng(const FullGraph& graph, const std::vector<v1::Closure>& closures,
                          const MapRenderOptions& options, const std::string& path);

}  // namespace loopmap

#endif  // LOOPMAP_TOOLS_MAP_RENDER_H_
