// The loopmap CLI's commands. Each Add*Command declares one CLI11 subcommand
// of `parent` with its own flags and positionals; when the command line
// chooses it, it sets `chosen`, which loopmap_main.cc runs once the whole
// line parsed. A command returns OK or an error whose message the CLI prints
// as one line on stderr (exit code 1; 2 for INVALID_ARGUMENT).
#ifndef LOOPMAP_TOOLS_COMMANDS_H_
#define LOOPMAP_TOOLS_COMMANDS_H_

#include <functional>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "client/map_client.h"
#include "tools/flags.h"

namespace loopmap {

// The command to run: `online` is handed a client of --server; `offline`
// needs no server. At most one is set.
struct ChosenCommand {
  std::function<absl::Status(MapClient&)> online;
  std::function<absl::Status()> offline;
};

// Makes `command`, when the command line chooses it, set chosen.online to
// run(client, *flags): `flags` is what the command's options are bound to.
template <typename Flags>
void RunsOnline(CLI::App& command, ChosenCommand& chosen, std::shared_ptr<Flags> flags,
                absl::Status (*run)(MapClient&, const Flags&)) {
  command.callback([&chosen, flags, run] {
    chosen.online = [flags, run](MapClient& client) { return run(client, *flags); };
  });
}

// The same for a command that needs no server.
template <typename Flags>
void RunsOffline(CLI::App& command, ChosenCommand& chosen, std::shared_ptr<Flags> flags,
                 absl::Status (*run)(const Flags&)) {
  command.callback(
      [&chosen, flags, run] { chosen.offline = [flags, run] { return run(*flags); }; });
}

// --map NAME, required by every command that reads or writes one map.
inline CLI::Option* AddMapFlag(CLI::App& command, std::string& map) {
  return command.add_option("--map", map, "map name")->required();
}

// --json: print the answer as JSON instead of text.
inline CLI::Option* AddJsonFlag(CLI::App& command, bool& json) {
  return command.add_flag("--json", json, "print JSON instead of text");
}

// Subcommands of `map` (the word "map" is declared by loopmap_main.cc).
void AddMapCreateCommand(CLI::App& map, ChosenCommand& chosen);
void AddMapListCommand(CLI::App& map, ChosenCommand& chosen);
void AddMapDeleteCommand(CLI::App& map, ChosenCommand& chosen);
void AddMapRenderCommand(CLI::App& map, ChosenCommand& chosen);
// A keyframe log, TUC, CARMEN or KITTI run streamed into a map
// (tools/replay_command.cc).
void AddReplayCommand(CLI::App& parent, ChosenCommand& chosen);
// A g2o/TORO pose graph into a new map, its loops proposed to the server.
void AddImportCommand(CLI::App& parent, ChosenCommand& chosen);
void AddGraphCommand(CLI::App& parent, ChosenCommand& chosen);
void AddVersionsCommand(CLI::App& parent, ChosenCommand& chosen);
void AddClosuresCommand(CLI::App& parent, ChosenCommand& chosen);
// Subcommand of `closure` (declared by loopmap_main.cc).
void AddClosureShowCommand(CLI::App& closure, ChosenCommand& chosen);
void AddNavigationCommand(CLI::App& parent, ChosenCommand& chosen);
// Operator rollback and version diffs (tools/rollback_commands.cc).
void AddRollbackCommand(CLI::App& parent, ChosenCommand& chosen);
void AddApproveCommand(CLI::App& parent, ChosenCommand& chosen);
void AddDiffCommand(CLI::App& parent, ChosenCommand& chosen);
// The closed-loop simulated robot against the server (tools/sim_command.cc).
void AddSimCommand(CLI::App& parent, ChosenCommand& chosen);
// A simulated keyframe log written to a directory. Needs no server.
void AddSimulateCommand(CLI::App& parent, ChosenCommand& chosen);
// Subcommands of `token` (declared by loopmap_main.cc; tools/token_commands.cc).
void AddTokenCommands(CLI::App& token, ChosenCommand& chosen);
// Offline: optimise a g2o/TORO pose-graph file. Needs no server.
void AddOptimizeCommand(CLI::App& parent, ChosenCommand& chosen);

}  // namespace loopmap

#endif  // LOOPMAP_TOOLS_COMMANDS_H_
