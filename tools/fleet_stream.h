// StreamSessions: a fleet replay's sending half. Each session of the input
// streams on its own gRPC stream, all at once, as its robot would; progress
// goes to stderr (all sessions' acks together) and each closure too unless
// `quiet`. The summary line says what every session sent and had acked.
//
// CountFrames: how many frames (connected components over the graph's
// edges) a map ends in. PrintFleetSummary: that, and the accepted closures
// that join two robots, judged against the rows' ground truth by seq.
#ifndef LOOPMAP_TOOLS_FLEET_STREAM_H_
#define LOOPMAP_TOOLS_FLEET_STREAM_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "client/map_client.h"
#include "tools/replay_input.h"

namespace loopmap {

// OK when every keyframe of every session was acked; otherwise the first
// session's error (or DATA_LOSS naming what was not acked).
absl::Status StreamSessions(MapClient& client, ReplayInput& source, bool quiet);

struct FleetFrames {
  int frames = 0;                     // Connected components of the graph.
  int64_t nodes_outside_largest = 0;  // Nodes not in the largest of them.
};
FleetFrames CountFrames(const FullGraph& graph);

void PrintFleetSummary(MapClient& client, const std::string& map,
                       const std::vector<KeyframeLogRow>& rows, const FullGraph& graph);

}  // namespace loopmap

#endif  // LOOPMAP_TOOLS_FLEET_STREAM_H_
