// The loopmap CLI's commands. Each returns OK or an error whose message the
// CLI prints as one line on stderr (exit code 1).
#ifndef LOOPMAP_TOOLS_COMMANDS_H_
#define LOOPMAP_TOOLS_COMMANDS_H_

#include "absl/status/status.h"
#include "client/map_client.h"
#include "tools/cli_args.h"

namespace loopmap {

absl::Status RunMapCreate(MapClient& client, const CliArgs& args);
absl::Status RunMapList(MapClient& client, const CliArgs& args);
absl::Status RunMapRender(MapClient& client, const CliArgs& args);
absl::Status RunReplay(MapClient& client, const CliArgs& args);
// A g2o/TORO pose graph into a new map, its loops proposed to the server.
absl::Status RunImport(MapClient& client, const CliArgs& args);
absl::Status RunGraph(MapClient& client, const CliArgs& args);
absl::Status RunVersions(MapClient& client, const CliArgs& args);
absl::Status RunClosures(MapClient& client, const CliArgs& args);
absl::Status RunClosureShow(MapClient& client, const CliArgs& args);
absl::Status RunNavigation(MapClient& client, const CliArgs& args);
// Operator rollback and version diffs (tools/rollback_commands.cc).
absl::Status RunRollback(MapClient& client, const CliArgs& args);
absl::Status RunDiff(MapClient& client, const CliArgs& args);
// The closed-loop simulated robot against the server (tools/sim_command.cc).
absl::Status RunSim(MapClient& client, const CliArgs& args);
// Needs no server.
absl::Status RunSimulate(const CliArgs& args);
// Offline: optimise a g2o/TORO pose-graph file. Needs no server.
absl::Status RunOptimize(const CliArgs& args);

}  // namespace loopmap

#endif  // LOOPMAP_TOOLS_COMMANDS_H_
