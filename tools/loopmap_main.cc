// loopmap: one CLI for robots, tools and operators.
//
//   loopmap [--server ADDR] COMMAND ...
//
// Exit code 0 on success; 1 with a one-line message on stderr on failure; 2 on
// a usage error.
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include "client/map_client.h"
#include "tools/cli_args.h"
#include "tools/commands.h"

namespace {

constexpr char kUsage[] =
    "usage: loopmap [--server HOST:PORT] COMMAND\n"
    "  map create NAME [--framework rank_based|bayes]   create an empty map\n"
    "  map list [--json]                   maps with node, version and closure counts\n"
    "  map render --map NAME --out FILE.png [--version V] [--gt LOGDIR]\n"
    "  replay --map NAME DIR [--robot ID] [--no-panoramic] [--quiet]\n"
    "                                      stream a keyframe-log directory\n"
    "  replay --map NAME --format carmen LOG[.gz] [--odometry-drift F --seed N] [--out MAP.png]\n"
    "                                      stream a CARMEN laser log, its odometry\n"
    "                                      drifted like wheel odometry at level F\n"
    "  replay --map NAME --format tuc INPUT.txt [--gt GT.txt] [--min-score S]\n"
    "                                      stream the TUC SLAM dataset, its loop\n"
    "                                      candidates as robot-proposed loops\n"
    "  import --map NAME FILE.g2o          a 2-D g2o/TORO pose graph into a new map: its\n"
    "                                      odometry streamed, its loops proposed\n"
    "  graph --map NAME [--version V] [--json|--g2o]\n"
    "  versions --map NAME [--json]         every version, active or abandoned\n"
    "  diff --map NAME V1 [V2] [--json]     nodes moved from V1 to V2 (default head)\n"
    "  rollback --map NAME --closure ID [--dry-run] [--operator WHO] [--reason TEXT] [--json]\n"
    "                                      revoke a closure: restore the version before it\n"
    "                                      and replay later inputs; --dry-run changes nothing\n"
    "  closures --map NAME [--json]\n"
    "  closure show --map NAME ID [--json]\n"
    "  navigation --map NAME --robot ID [--json]   where the robot should go next\n"
    "  sim --map NAME [--world loop|aliased] [--seed N] [--steps K] [--out DIR] [--robot ID]\n"
    "                                      closed-loop simulated robot obeying the server\n"
    "  simulate --out DIR [--world NAME] [--seed N]   (no server needed)\n"
    "  optimize FILE [--gt FILE] [--json] [--init tree|file|odometry] [--robust [--out FILE.png]]\n"
    "                                      optimise a g2o/TORO file (no server needed)\n";

int Fail(const absl::Status& status) {
  // A server too old for a call answers UNIMPLEMENTED with no message.
  const std::string message =
      status.message().empty() ? status.ToString() : std::string(status.message());
  std::fprintf(stderr, "loopmap: %s\n", message.c_str());
  return status.code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> argv_list(argv + 1, argv + argc);
  absl::StatusOr<loopmap::CliArgs> parsed = loopmap::CliArgs::Parse(
      argv_list, {"json", "g2o", "no-panoramic", "help", "quiet", "dry-run", "robust"});
  if (!parsed.ok()) return Fail(parsed.status());
  loopmap::CliArgs args = *std::move(parsed);
  std::vector<std::string> words = args.positional();
  if (words.empty() || args.has("help")) {
    std::fputs(kUsage, words.empty() && !args.has("help") ? stderr : stdout);
    return words.empty() && !args.has("help") ? 2 : 0;
  }
  absl::Status known = args.OnlyKnown({"server", "json",      "g2o",     "map",           "version",
                                       "out",    "gt",        "robot",   "no-panoramic",  "world",
                                       "seed",   "help",      "format",  "min-score",     "quiet",
                                       "steps",  "closure",   "dry-run", "operator",      "reason",
                                       "init",   "framework", "robust",  "odometry-drift"});
  if (!known.ok()) return Fail(known);

  // Commands are one or two words; the rest are their positional arguments.
  auto rest = [&](size_t n) { return args.Shift(n); };
  const std::string command = words[0];
  const std::string sub = words.size() > 1 ? words[1] : "";
  if (command == "simulate") {
    const absl::Status status = loopmap::RunSimulate(rest(1));
    return status.ok() ? 0 : Fail(status);
  }

  if (command == "optimize") {
    const absl::Status status = loopmap::RunOptimize(rest(1));
    return status.ok() ? 0 : Fail(status);
  }

  const std::string server = args.get("server").value_or("127.0.0.1:50051");
  std::unique_ptr<loopmap::MapClient> client = loopmap::MapClient::Connect(server);
  absl::Status status;
  if (command == "map" && sub == "create") {
    status = loopmap::RunMapCreate(*client, rest(2));
  } else if (command == "map" && sub == "list") {
    status = loopmap::RunMapList(*client, rest(2));
  } else if (command == "map" && sub == "render") {
    status = loopmap::RunMapRender(*client, rest(2));
  } else if (command == "replay") {
    status = loopmap::RunReplay(*client, rest(1));
  } else if (command == "import") {
    status = loopmap::RunImport(*client, rest(1));
  } else if (command == "graph") {
    status = loopmap::RunGraph(*client, rest(1));
  } else if (command == "versions") {
    status = loopmap::RunVersions(*client, rest(1));
  } else if (command == "closures") {
    status = loopmap::RunClosures(*client, rest(1));
  } else if (command == "rollback") {
    status = loopmap::RunRollback(*client, rest(1));
  } else if (command == "diff") {
    status = loopmap::RunDiff(*client, rest(1));
  } else if (command == "navigation") {
    status = loopmap::RunNavigation(*client, rest(1));
  } else if (command == "sim") {
    status = loopmap::RunSim(*client, rest(1));
  } else if (command == "closure" && sub == "show") {
    status = loopmap::RunClosureShow(*client, rest(2));
  } else {
    std::fprintf(stderr, "loopmap: unknown command \"%s\"\n%s", command.c_str(), kUsage);
    return 2;
  }
  if (!status.ok()) {
    if (status.code() == absl::StatusCode::kUnavailable) {
      std::fprintf(stderr, "loopmap: server %s: %s\n", server.c_str(),
                   std::string(status.message()).c_str());
      return 1;
    }
    return Fail(status);
  }
  return 0;
}
