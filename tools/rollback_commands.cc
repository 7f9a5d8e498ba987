// loopmap rollback / approve / diff: an operator's decisions on closures.
//
//   loopmap rollback --map M --closure ID [--dry-run] [--operator WHO] [--reason TEXT] [--json]
//   loopmap approve --map M --closure ID [--dry-run] [--operator WHO] [--reason TEXT] [--json]
//   loopmap diff --map M V1 [V2] [--json]
//
// Rollback and diff print what changed (closures revoked, nodes moved, max
// and mean correction); approve, which moves nothing, names the version it
// makes and the robot it releases from validating. A dry run prints exactly
// what the decision would do and changes nothing.
#include <cstdio>
#include <memory>
#include <string>

#include "base/status_macros.h"
#include "google/protobuf/util/json_util.h"
#include "tools/commands.h"

namespace loopmap {
namespace {

absl::Status PrintAsJson(const google::protobuf::Message& message) {
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  if (!google::protobuf::util::MessageToJsonString(message, &json, options).ok()) {
    return absl::InternalError("could not print the response as JSON");
  }
  std::fputs(json.c_str(), stdout);
  return absl::OkStatus();
}

template <typename Moves>
void PrintMoves(const Moves& moves, int limit) {
  int shown = 0;
  for (const v1::NodeMove& move : moves) {
    if (shown++ == limit) break;
    std::printf("  node %6lld  (%8.3f, %8.3f) -> (%8.3f, %8.3f)  moved %.3f m, turned %.3f rad\n",
                static_cast<long long>(move.node()), move.from().x(), move.from().y(),
                move.to().x(), move.to().y(), move.moved_m(), move.turned_rad());
  }
}

// Rollback and approval take the same flags.
struct DecisionFlags {
  std::string map;
  int64_t closure = 0;
  bool dry_run = false;
  std::string operator_id;
  std::string reason;
  bool json = false;
};

absl::Status RunRollback(MapClient& client, const DecisionFlags& flags) {
  const std::string& map = flags.map;
  const int64_t closure_id = flags.closure;
  v1::RollbackRequest request;
  request.set_map(map);
  request.set_closure_id(closure_id);
  request.set_dry_run(flags.dry_run);
  request.set_operator_id(flags.operator_id);
  request.set_reason(flags.reason);
  LM_ASSIGN_OR_RETURN(v1::RollbackResponse response, client.Rollback(request));
  if (flags.json) return PrintAsJson(response);
  std::printf(
      "%s closure %lld of map \"%s\": restore version %lld, replay %d inputs, new head %lld\n",
      response.dry_run() ? "would roll back" : "rolled back", static_cast<long long>(closure_id),
      map.c_str(), static_cast<long long>(response.restored_version()), response.replayed_inputs(),
      static_cast<long long>(response.new_head()));
  std::printf("closures revoked:");
  for (int64_t id : response.revoked_closures()) std::printf(" %lld", static_cast<long long>(id));
  std::printf("\nnodes moved: %lld, max correction %.3f m, mean %.3f m\n",
              static_cast<long long>(response.nodes_moved()), response.max_correction_m(),
              response.mean_correction_m());
  PrintMoves(response.moves(), 10);
  return absl::OkStatus();
}

absl::Status RunApprove(MapClient& client, const DecisionFlags& flags) {
  v1::ApproveClosureRequest request;
  request.set_map(flags.map);
  request.set_closure_id(flags.closure);
  request.set_dry_run(flags.dry_run);
  request.set_operator_id(flags.operator_id);
  request.set_reason(flags.reason);
  LM_ASSIGN_OR_RETURN(v1::ApproveClosureResponse response, client.ApproveClosure(request));
  if (flags.json) return PrintAsJson(response);
  std::printf("%s closure %lld of map \"%s\" as %s: version %lld, ",
              response.dry_run() ? "would approve" : "approved",
              static_cast<long long>(response.closure_id()), flags.map.c_str(),
              response.actor().c_str(), static_cast<long long>(response.version()));
  if (response.released_robot().empty()) {
    std::printf("no robot was validating it\n");
  } else {
    std::printf("robot \"%s\" stops validating it\n", response.released_robot().c_str());
  }
  return absl::OkStatus();
}

// The flags of a decision on one closure; `verb` names it in the help.
std::shared_ptr<DecisionFlags> AddDecisionFlags(CLI::App& command, const std::string& verb) {
  auto flags = std::make_shared<DecisionFlags>();
  AddMapFlag(command, flags->map);
  command.add_option("--closure", flags->closure, "id of the closure to " + verb)
      ->required()
      ->check(AtLeast(1));
  command.add_flag("--dry-run", flags->dry_run, "print what would change, change nothing");
  command.add_option("--operator", flags->operator_id,
                     "who decides, for the audit (with auth on: the token's name)");
  command.add_option("--reason", flags->reason, "why, for the audit");
  AddJsonFlag(command, flags->json);
  return flags;
}

struct DiffFlags {
  std::string map;
  int64_t from = 0;
  int64_t to = 0;  // 0: the head.
  bool json = false;
};

absl::Status RunDiff(MapClient& client, const DiffFlags& flags) {
  const int64_t from = flags.from;
  const int64_t to = flags.to;
  v1::DiffVersionsRequest request;
  request.set_map(flags.map);
  request.set_from_version(from);
  request.set_to_version(to);
  LM_ASSIGN_OR_RETURN(v1::DiffVersionsResponse response, client.DiffVersions(request));
  if (flags.json) return PrintAsJson(response);
  std::printf(
      "version %lld -> %s: %lld nodes compared, %lld moved (max %.3f m, mean %.3f m), %lld added, "
      "%lld removed\n",
      static_cast<long long>(from), to == 0 ? "head" : std::to_string(to).c_str(),
      static_cast<long long>(response.nodes_compared()),
      static_cast<long long>(response.nodes_moved()), response.max_moved_m(),
      response.mean_moved_m(), static_cast<long long>(response.nodes_added()),
      static_cast<long long>(response.nodes_removed()));
  PrintMoves(response.moves(), 20);
  return absl::OkStatus();
}

}  // namespace

void AddRollbackCommand(CLI::App& parent, ChosenCommand& chosen) {
  CLI::App* command = parent.add_subcommand(
      "rollback",
      "revoke a closure: restore the version before it and replay later inputs; --dry-run "
      "changes nothing");
  RunsOnline(*command, chosen, AddDecisionFlags(*command, "revoke"), &RunRollback);
}

void AddApproveCommand(CLI::App& parent, ChosenCommand& chosen) {
  CLI::App* command = parent.add_subcommand(
      "approve",
      "accept a pending closure without waiting for its robot to validate it; later replays "
      "keep it");
  RunsOnline(*command, chosen, AddDecisionFlags(*command, "approve"), &RunApprove);
}

void AddDiffCommand(CLI::App& parent, ChosenCommand& chosen) {
  auto flags = std::make_shared<DiffFlags>();
  CLI::App* command = parent.add_subcommand("diff", "nodes moved from version V1 to V2");
  AddMapFlag(*command, flags->map);
  command->add_option("V1", flags->from, "version to compare from")->required();
  command->add_option("V2", flags->to, "version to compare to; 0 = the head")
      ->capture_default_str();
  AddJsonFlag(*command, flags->json);
  RunsOnline(*command, chosen, flags, &RunDiff);
}

}  // namespace loopmap
