// JSON forms of the wire messages for the CLI's --json output. Field names
// follow the proto; ids are numbers.
#ifndef LOOPMAP_TOOLS_JSON_CONVERT_H_
#define LOOPMAP_TOOLS_JSON_CONVERT_H_

#include "loopmap/v1/map_service.pb.h"
#include "nlohmann/json.hpp"

namespace loopmap {

nlohmann::json ToJson(const v1::Pose2D& pose);
nlohmann::json ToJson(const v1::MapInfo& map);
nlohmann::json ToJson(const v1::GraphNode& node);
nlohmann::json ToJson(const v1::GraphEdge& edge);
nlohmann::json ToJson(const v1::Closure& closure);
nlohmann::json ToJson(const v1::CandidateAuditRecord& audit);
nlohmann::json ToJson(const v1::VersionInfo& version);
nlohmann::json ToJson(const v1::TokenInfo& token);
const char* StateName(v1::ClosureState state);
// `json` indented by 2 on stdout, with a newline: every command's --json.
void PrintJson(const nlohmann::json& json);

}  // namespace loopmap

#endif  // LOOPMAP_TOOLS_JSON_CONVERT_H_
