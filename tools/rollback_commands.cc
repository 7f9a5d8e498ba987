// loopmap rollback / diff: an operator's view of restorations.
//
//   loopmap rollback --map M --closure ID [--dry-run] [--operator WHO] [--reason TEXT] [--json]
//   loopmap diff --map M V1 [V2] [--json]
//
// Both print what changed (closures revoked, nodes moved, max and mean
// correction); a dry run prints exactly what the rollback would do and
// changes nothing.
#include <cstdio>
#include <string>

#include "absl/strings/numbers.h"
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

}  // namespace

absl::Status RunRollback(MapClient& client, const CliArgs& args) {
  v1::RollbackRequest request;
  LM_ASSIGN_OR_RETURN(std::string map, args.required("map"));
  LM_ASSIGN_OR_RETURN(std::string closure, args.required("closure"));
  int64_t closure_id = 0;
  if (!absl::SimpleAtoi(closure, &closure_id) || closure_id <= 0) {
    return absl::InvalidArgumentError("--closure must be a closure id (> 0), got \"" + closure +
                                      "\"");
  }
  request.set_map(map);
  request.set_closure_id(closure_id);
  request.set_dry_run(args.has("dry-run"));
  request.set_operator_id(args.get("operator").value_or(""));
  request.set_reason(args.get("reason").value_or(""));
  LM_ASSIGN_OR_RETURN(v1::RollbackResponse response, client.Rollback(request));
  if (args.has("json")) return PrintAsJson(response);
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

absl::Status RunDiff(MapClient& client, const CliArgs& args) {
  LM_ASSIGN_OR_RETURN(std::string map, args.required("map"));
  const std::vector<std::string>& versions = args.positional();
  int64_t from = 0;
  int64_t to = 0;
  if (versions.empty() || versions.size() > 2 || !absl::SimpleAtoi(versions[0], &from) ||
      (versions.size() == 2 && !absl::SimpleAtoi(versions[1], &to))) {
    return absl::InvalidArgumentError("usage: diff --map NAME V1 [V2]");
  }
  v1::DiffVersionsRequest request;
  request.set_map(map);
  request.set_from_version(from);
  request.set_to_version(to);
  LM_ASSIGN_OR_RETURN(v1::DiffVersionsResponse response, client.DiffVersions(request));
  if (args.has("json")) return PrintAsJson(response);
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

}  // namespace loopmap
