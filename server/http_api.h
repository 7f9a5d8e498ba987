// HttpApi: loopmapd's HTTP surface (loopmapd --http HOST:PORT), on
// cpp-httplib: JSON reads of what the CLI's --json gives, the rollback action
// with its dry run, /healthz and /metrics (Prometheus text).
//
//   GET  /                                         the audit page (web/audit_page.html)
//   POST /login, /logout                           the page's token as an HttpOnly cookie
//   GET  /healthz                                  "ok" (no token)
//   GET  /metrics                                  Prometheus text (any token;
//                                                  a scoped one sees its map)
//   GET  /api/v1/maps
//   GET  /api/v1/maps/M/graph[?version=V]
//   GET  /api/v1/maps/M/versions
//   GET  /api/v1/maps/M/diff?from=V1[&to=V2][&min_move_m=X]
//   GET  /api/v1/maps/M/closures[?state=S][&method=X][&detector=D][&min_score=F]
//   GET  /api/v1/maps/M/closures/ID                 the closure and its audit
//   GET  /api/v1/maps/M/closures/ID/matches         its verified matches (closure_matches.h)
//   GET  /api/v1/maps/M/nodes/N/image|scan          what the node's keyframe carried
//   GET  /api/v1/maps/M/navigation?robot=R
//   POST /api/v1/maps/M/closures/ID/rollback       body {"dry_run": bool, "reason": "..."}
//
// Bodies are the wire API's messages as protobuf's JSON mapping with the
// proto field names (`GET .../closures` is ListClosuresResponse). Access is the
// gRPC services': `Authorization: Bearer TOKEN` (or the login cookie, with
// which a POST must also carry X-Loopmap-Request, which another site's form
// cannot send), the same roles and scopes
// (401 for no or a bad token, 403 for a role or scope that does not allow).
// Errors are {"code": "NOT_FOUND", "error": "..."} with the matching HTTP
// status (400 names the bad parameter), and change nothing. Request bodies
// over 64 KiB are refused with 413 before they are read.
//
// The handlers decide access here and then call the gRPC handlers themselves
// (with auth already settled), so both surfaces validate and answer alike.
// Thread-safety: httplib calls handlers from its thread pool; everything they
// touch is thread-safe.
#ifndef LOOPMAP_SERVER_HTTP_API_H_
#define LOOPMAP_SERVER_HTTP_API_H_

#include <string>

#include "server/auth/call_authorizer.h"
#include "server/map_registry.h"
#include "server/map_service.h"
#include "server/server_metrics.h"

namespace httplib {
class Server;
}  // namespace httplib

namespace loopmap {

class HttpApi {
 public:
  // Every pointer must outlive the api; `db_path` is measured for /metrics;
  // `https`: the login cookie is marked Secure.
  HttpApi(MapRegistry* registry, const CallAuthorizer* auth, ServerMetrics* metrics,
          std::string db_path, bool https = false);

  // Adds every route above (and the 404 for the rest) to `server`.
  void Register(httplib::Server& server);

 private:
  MapRegistry* const registry_;
  const CallAuthorizer* const auth_;
  ServerMetrics* const metrics_;
  const std::string db_path_;
  const bool https_;
  // The gRPC handlers with auth off: HttpApi has already decided.
  MapServiceImpl service_;
};

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_HTTP_API_H_
