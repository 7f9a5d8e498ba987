#include "server/http_api.h"

#include <sys/stat.h>

#include <optional>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "google/protobuf/util/json_util.h"
#include "httplib.h"
#include "nlohmann/json.hpp"
#include "server/closure_matches.h"
#include "server/http_reply.h"
#include "server/proto_convert.h"
#include "server/stored_keyframe.h"
#include "server/web/embedded_page.h"
#include "storage/whole_graph_read.h"

namespace loopmap {

namespace {

constexpr size_t kMaxBody = 64 << 10;

std::optional<v1::ClosureState> ParseState(const std::string& name) {
  for (v1::ClosureState state :
       {v1::CLOSURE_STATE_CANDIDATE, v1::CLOSURE_STATE_REJECTED, v1::CLOSURE_STATE_PENDING,
        v1::CLOSURE_STATE_ACCEPTED, v1::CLOSURE_STATE_REVOKED}) {
    if (name == ClosureStateName(static_cast<ClosureState>(state))) return state;
  }
  return std::nullopt;
}

constexpr char kCookie[] = "loopmap_token";

// The token the login form stored in the cookie, if any.
std::optional<std::string> CookieToken(const httplib::Request& req) {
  if (!req.has_header("Cookie")) return std::nullopt;
  for (absl::string_view part : absl::StrSplit(req.get_header_value("Cookie"), ';')) {
    part = absl::StripAsciiWhitespace(part);
    if (absl::ConsumePrefix(&part, absl::StrCat(kCookie, "="))) return std::string(part);
  }
  return std::nullopt;
}

int64_t DatabaseBytes(const std::string& path) {
  int64_t total = 0;
  for (const std::string& file : {path, path + "-wal"}) {
    struct stat info;
    if (::stat(file.c_str(), &info) == 0) total += info.st_size;
  }
  return total;
}

}  // namespace

HttpApi::HttpApi(MapRegistry* registry, const CallAuthorizer* auth, ServerMetrics* metrics,
                 std::string db_path, bool https)
    : registry_(registry),
      auth_(auth),
      metrics_(metrics),
      db_path_(std::move(db_path)),
      https_(https),
      service_(registry, {}, MapServiceImpl::NoAuth(), metrics) {}

void HttpApi::Register(httplib::Server& server) {
  // Who is calling, and may they `action` on `map`? (The header's value, as
  // gRPC's authorization metadata.)
  auto caller = [this](const httplib::Request& req, Action action,
                       const std::string& map) -> absl::StatusOr<Principal> {
    // The header, else the page's cookie (then a write must carry the page's
    // own header: another site's form cannot set it, so it cannot forge one).
    std::optional<std::string> value;
    if (req.has_header("Authorization")) {
      value = req.get_header_value("Authorization");
    } else if (std::optional<std::string> cookie = CookieToken(req)) {
      if (req.method != "GET" && !req.has_header("X-Loopmap-Request")) {
        return absl::PermissionDeniedError(
            "a write authenticated by the page's cookie must send X-Loopmap-Request");
      }
      value = "Bearer " + *cookie;
    }
    absl::StatusOr<Principal> principal =
        auth_->Authenticate(value ? std::optional<absl::string_view>(*value) : std::nullopt);
    if (!principal.ok()) return principal.status();
    if (absl::Status allowed = Authorize(*principal, action, map); !allowed.ok()) return allowed;
    return principal;
  };

  server.set_payload_max_length(kMaxBody);
  server.set_logger([this](const httplib::Request&, const httplib::Response& res) {
    metrics_->ObserveHttpRequest(res.status);
  });
  server.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;  // A handler answered already.
    const absl::Status status =
        res.status == 413
            ? absl::InvalidArgumentError(absl::StrCat("body over ", kMaxBody, " bytes"))
            : absl::NotFoundError(absl::StrCat("no such resource: ", req.method, " ", req.path));
    const int code = res.status == 413 ? 413 : 404;
    ReplyError(res, status);
    res.status = code;
  });

  server.Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
    res.set_content("ok\n", "text/plain");
  });

  // The page holds no data (it reads /api/v1 as the logged-in token).
  server.Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_header("Content-Security-Policy",
                   "default-src 'self'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
                   "img-src 'self'");
    res.set_header("X-Frame-Options", "DENY");
    res.set_content(std::string(kAuditPage), "text/html; charset=utf-8");
  });

  // The login form: a valid token becomes an HttpOnly cookie for the page.
  server.Post("/login", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string token = req.get_param_value("token");
    absl::StatusOr<Principal> who = auth_->Authenticate("Bearer " + token);
    if (token.empty() || !who.ok()) {
      return ReplyError(res,
                        who.ok() ? absl::UnauthenticatedError("token is empty") : who.status());
    }
    res.set_header("Set-Cookie",
                   absl::StrCat(kCookie, "=", token, "; Path=/; HttpOnly; SameSite=Strict",
                                https_ ? "; Secure" : ""));
    res.set_redirect("/", 303);
  });
  server.Post("/logout", [](const httplib::Request&, httplib::Response& res) {
    res.set_header("Set-Cookie",
                   absl::StrCat(kCookie, "=; Path=/; HttpOnly; SameSite=Strict; Max-Age=0"));
    res.set_redirect("/", 303);
  });

  // What the page draws of a node: the image or the scan its keyframe carried.
  server.Get(R"(/api/v1/maps/([^/]+)/nodes/(\d+)/(image|scan))", [this, caller](
                                                                     const httplib::Request& req,
                                                                     httplib::Response& res) {
    const std::string map = req.matches[1];
    absl::StatusOr<Principal> who = caller(req, Action::kRead, map);
    if (!who.ok()) return ReplyError(res, who.status());
    absl::StatusOr<int64_t> node = PathInt(req, 2, "node id");
    if (!node.ok()) return ReplyError(res, node.status());
    absl::StatusOr<v1::Keyframe> keyframe = StoredKeyframe(*registry_->store(), map, *node);
    if (!keyframe.ok()) return ReplyError(res, keyframe.status());
    if (req.matches[3] == "image") {
      if (keyframe->image().empty()) {
        return ReplyError(
            res, absl::NotFoundError(absl::StrCat("node ", *node, "'s keyframe carried no image")));
      }
      const bool png = keyframe->image().rfind("\x89PNG", 0) == 0;
      res.set_content(keyframe->image(), png ? "image/png" : "image/jpeg");
      return;
    }
    if (keyframe->scan().ranges().empty()) {
      return ReplyError(
          res, absl::NotFoundError(absl::StrCat("node ", *node, "'s keyframe carried no scan")));
    }
    ReplyMessage(res, keyframe->scan());
  });

  server.Get("/metrics", [this, caller](const httplib::Request& req, httplib::Response& res) {
    absl::StatusOr<Principal> who = caller(req, Action::kRead, "");
    if (!who.ok()) return ReplyError(res, who.status());
    absl::StatusOr<std::vector<MapRecord>> maps = registry_->store()->ListMaps();
    if (!maps.ok()) return ReplyError(res, maps.status());
    std::vector<ServerMetrics::MapGauges> gauges;
    for (const MapRecord& map : *maps) {
      if (!InScope(*who, map.name)) continue;
      absl::StatusOr<std::shared_ptr<MapSession>> session = registry_->Get(map.name);
      if (!session.ok()) return ReplyError(res, session.status());
      absl::StatusOr<std::vector<RestorationRecord>> restorations =
          registry_->store()->ListRestorations(map.id);
      if (!restorations.ok()) return ReplyError(res, restorations.status());
      gauges.push_back(
          {map.name, (*session)->summary(), static_cast<int64_t>(restorations->size())});
    }
    res.set_content(metrics_->Render(gauges, DatabaseBytes(db_path_), who->map),
                    "text/plain; version=0.0.4");
  });

  server.Delete(R"(/api/v1/maps/([^/]+))",
                [this, caller](const httplib::Request& req, httplib::Response& res) {
                  v1::DeleteMapRequest request;
                  request.set_name(req.matches[1]);
                  absl::StatusOr<Principal> who = caller(req, Action::kDeleteMap, request.name());
                  if (!who.ok()) return ReplyError(res, who.status());
                  // The page's service has auth off: its tokens are revoked here.
                  absl::StatusOr<std::vector<std::string>> revoked =
                      RevokeTokensOfMap(*registry_->store(), *auth_, request.name());
                  if (!revoked.ok()) return ReplyError(res, revoked.status());
                  grpc::ServerContext context;
                  v1::DeleteMapResponse response;
                  const grpc::Status status = service_.DeleteMap(&context, &request, &response);
                  for (const std::string& name : *revoked) response.add_revoked_tokens(name);
                  Reply(res, status, response);
                });

  server.Get("/api/v1/maps", [this, caller](const httplib::Request& req, httplib::Response& res) {
    absl::StatusOr<Principal> who = caller(req, Action::kRead, "");
    if (!who.ok()) return ReplyError(res, who.status());
    grpc::ServerContext context;
    v1::ListMapsResponse all;
    const grpc::Status status = service_.ListMaps(&context, nullptr, &all);
    v1::ListMapsResponse visible;
    for (const v1::MapInfo& map : all.maps()) {
      if (InScope(*who, map.name())) *visible.add_maps() = map;
    }
    Reply(res, status, visible);
  });

  server.Get(R"(/api/v1/maps/([^/]+)/graph)", [this, caller](const httplib::Request& req,
                                                             httplib::Response& res) {
    const std::string map = req.matches[1];
    absl::StatusOr<Principal> who = caller(req, Action::kRead, map);
    if (!who.ok()) return ReplyError(res, who.status());
    absl::StatusOr<int64_t> version = IntParam(req, "version", 0, 0);
    if (!version.ok()) return ReplyError(res, version.status());
    absl::StatusOr<MapRecord> record = registry_->store()->GetMap(map);
    if (!record.ok()) return ReplyError(res, record.status());
    absl::StatusOr<GraphPage> graph = ReadWholeGraph(
        *registry_->store(), record->id, *version == 0 ? VersionId() : VersionId(*version),
        {.page_size = 10000, .with_edges = true});
    if (!graph.ok()) return ReplyError(res, graph.status());
    v1::GraphChunk chunk;
    chunk.set_version(graph->version.valid() ? graph->version.value() : 0);
    for (const NodeRecord& node : graph->nodes) *chunk.add_nodes() = ToProto(node);
    for (const StoredEdge& edge : graph->edges) *chunk.add_edges() = ToProto(edge.edge);
    ReplyMessage(res, chunk);
  });

  server.Get(R"(/api/v1/maps/([^/]+)/versions)",
             [this, caller](const httplib::Request& req, httplib::Response& res) {
               v1::ListVersionsRequest request;
               request.set_map(req.matches[1]);
               absl::StatusOr<Principal> who = caller(req, Action::kRead, request.map());
               if (!who.ok()) return ReplyError(res, who.status());
               grpc::ServerContext context;
               v1::ListVersionsResponse response;
               Reply(res, service_.ListVersions(&context, &request, &response), response);
             });

  server.Get(R"(/api/v1/maps/([^/]+)/diff)",
             [this, caller](const httplib::Request& req, httplib::Response& res) {
               v1::DiffVersionsRequest request;
               request.set_map(req.matches[1]);
               absl::StatusOr<Principal> who = caller(req, Action::kRead, request.map());
               if (!who.ok()) return ReplyError(res, who.status());
               if (!req.has_param("from")) {
                 return ReplyError(res, absl::InvalidArgumentError("from is required"));
               }
               absl::StatusOr<int64_t> from = IntParam(req, "from", 0, 1);
               absl::StatusOr<int64_t> to = IntParam(req, "to", 0, 0);
               absl::StatusOr<double> min_move = DoubleParam(req, "min_move_m", 0);
               for (const absl::Status& status : {from.status(), to.status(), min_move.status()}) {
                 if (!status.ok()) return ReplyError(res, status);
               }
               request.set_from_version(*from);
               request.set_to_version(*to);
               request.set_min_move_m(*min_move);
               grpc::ServerContext context;
               v1::DiffVersionsResponse response;
               Reply(res, service_.DiffVersions(&context, &request, &response), response);
             });

  server.Get(R"(/api/v1/maps/([^/]+)/closures)", [this, caller](const httplib::Request& req,
                                                                httplib::Response& res) {
    v1::ListClosuresRequest request;
    request.set_map(req.matches[1]);
    absl::StatusOr<Principal> who = caller(req, Action::kRead, request.map());
    if (!who.ok()) return ReplyError(res, who.status());
    std::optional<v1::ClosureState> state;
    if (req.has_param("state")) {
      state = ParseState(req.get_param_value("state"));
      if (!state) {
        return ReplyError(res, absl::InvalidArgumentError(absl::StrCat(
                                   "state must be candidate, rejected, pending, accepted or "
                                   "revoked, got \"",
                                   req.get_param_value("state"), "\"")));
      }
    }
    absl::StatusOr<double> min_score = DoubleParam(req, "min_score", -1e300);
    if (!min_score.ok()) return ReplyError(res, min_score.status());
    grpc::ServerContext context;
    v1::ListClosuresResponse all;
    const grpc::Status status = service_.ListClosures(&context, &request, &all);
    v1::ListClosuresResponse kept;
    for (const v1::Closure& closure : all.closures()) {
      if (state && closure.state() != *state) continue;
      if (req.has_param("method") && closure.method() != req.get_param_value("method")) continue;
      if (req.has_param("robot") && closure.query_robot() != req.get_param_value("robot") &&
          closure.matched_robot() != req.get_param_value("robot")) {
        continue;
      }
      if (req.has_param("detector") && closure.detector() != req.get_param_value("detector")) {
        continue;
      }
      if (closure.appearance_score() < *min_score) continue;
      *kept.add_closures() = closure;
    }
    Reply(res, status, kept);
  });

  server.Get(R"(/api/v1/maps/([^/]+)/closures/(\d+))",
             [this, caller](const httplib::Request& req, httplib::Response& res) {
               v1::GetClosureRequest request;
               request.set_map(req.matches[1]);
               absl::StatusOr<Principal> who = caller(req, Action::kRead, request.map());
               if (!who.ok()) return ReplyError(res, who.status());
               absl::StatusOr<int64_t> id = PathInt(req, 2, "closure id");
               if (!id.ok()) return ReplyError(res, id.status());
               request.set_closure_id(*id);
               grpc::ServerContext context;
               v1::GetClosureResponse response;
               Reply(res, service_.GetClosure(&context, &request, &response), response);
             });

  server.Get(R"(/api/v1/maps/([^/]+)/closures/(\d+)/matches)",
             [this, caller](const httplib::Request& req, httplib::Response& res) {
               const std::string map = req.matches[1];
               absl::StatusOr<Principal> who = caller(req, Action::kRead, map);
               if (!who.ok()) return ReplyError(res, who.status());
               absl::StatusOr<int64_t> id = PathInt(req, 2, "closure id");
               if (!id.ok()) return ReplyError(res, id.status());
               absl::StatusOr<MapRecord> record = registry_->store()->GetMap(map);
               if (!record.ok()) return ReplyError(res, record.status());
               absl::StatusOr<ClosureDetail> detail =
                   registry_->store()->GetClosure(record->id, ClosureId(*id));
               if (!detail.ok()) return ReplyError(res, detail.status());
               absl::StatusOr<v1::Keyframe> query =
                   StoredKeyframe(*registry_->store(), map, detail->closure.query.value());
               if (!query.ok()) return ReplyError(res, query.status());
               absl::StatusOr<v1::Keyframe> matched =
                   StoredKeyframe(*registry_->store(), map, detail->closure.matched.value());
               if (!matched.ok()) return ReplyError(res, matched.status());
               absl::StatusOr<ClosureMatches> matches =
                   RecomputeClosureMatches(*query, *matched, registry_->options().engine);
               if (!matches.ok()) return ReplyError(res, matches.status());
               nlohmann::json body = {
                   {"query_size", {matches->query_width, matches->query_height}},
                   {"matched_size", {matches->matched_width, matches->matched_height}},
                   {"matches", matches->matches},
                   {"inliers", matches->inliers},
                   {"reason", matches->reason},
                   {"inlier_pixels", matches->inlier_pixels}};
               res.set_content(body.dump(), "application/json");
             });

  server.Get(R"(/api/v1/maps/([^/]+)/navigation)",
             [this, caller](const httplib::Request& req, httplib::Response& res) {
               v1::GetNavigationTargetRequest request;
               request.set_map(req.matches[1]);
               absl::StatusOr<Principal> who = caller(req, Action::kRead, request.map());
               if (!who.ok()) return ReplyError(res, who.status());
               request.set_robot_id(req.get_param_value("robot"));
               grpc::ServerContext context;
               v1::GetNavigationTargetResponse response;
               Reply(res, service_.GetNavigationTarget(&context, &request, &response), response);
             });

  // A decision on one closure (rollback, approval): the body is optional,
  // {"dry_run": bool, "reason": string}; the token names the operator, as
  // over gRPC.
  auto decide = [this, caller]<typename Request, typename Response>(grpc::Status (
                    MapServiceImpl::*method)(grpc::ServerContext*, const Request*, Response*)) {
    return [this, caller, method](const httplib::Request& req, httplib::Response& res) {
      Request request;
      request.set_map(req.matches[1]);
      absl::StatusOr<Principal> who = caller(req, Action::kDecide, request.map());
      if (!who.ok()) return ReplyError(res, who.status());
      absl::StatusOr<int64_t> id = PathInt(req, 2, "closure id");
      if (!id.ok()) return ReplyError(res, id.status());
      request.set_closure_id(*id);
      const nlohmann::json body = req.body.empty()
                                      ? nlohmann::json::object()
                                      : nlohmann::json::parse(req.body, nullptr, false);
      if (body.is_discarded() || !body.is_object()) {
        return ReplyError(res, absl::InvalidArgumentError("body is not a JSON object"));
      }
      for (const auto& [key, value] : body.items()) {
        if (key == "dry_run" && value.is_boolean()) {
          request.set_dry_run(value.template get<bool>());
        } else if (key == "reason" && value.is_string()) {
          request.set_reason(value.template get<std::string>());
        } else {
          return ReplyError(
              res, absl::InvalidArgumentError(
                       absl::StrCat("body.", key, ": expected dry_run (bool) or reason (string)")));
        }
      }
      request.set_operator_id(who->name);
      grpc::ServerContext context;
      Response response;
      Reply(res, (service_.*method)(&context, &request, &response), response);
    };
  };
  server.Post(R"(/api/v1/maps/([^/]+)/closures/(\d+)/rollback)", decide(&MapServiceImpl::Rollback));
  server.Post(R"(/api/v1/maps/([^/]+)/closures/(\d+)/approve)",
              decide(&MapServiceImpl::ApproveClosure));
}

}  // namespace loopmap
