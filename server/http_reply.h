// Replies of loopmapd's HTTP surface: statuses as HTTP codes and JSON
// errors, wire messages as protobuf's JSON mapping, and the parsing of query
// and path parameters with errors that name them.
#ifndef LOOPMAP_SERVER_HTTP_REPLY_H_
#define LOOPMAP_SERVER_HTTP_REPLY_H_

#include <cstdint>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "google/protobuf/message.h"
#include "grpcpp/support/status.h"
#include "httplib.h"

namespace loopmap {

// 400 INVALID_ARGUMENT/OUT_OF_RANGE, 401, 403, 404, 409 ALREADY_EXISTS /
// FAILED_PRECONDITION / ABORTED, 503 UNAVAILABLE, 500 for the rest.
int HttpStatus(absl::StatusCode code);

// {"code": "NOT_FOUND", "error": "..."} with the matching status (and
// WWW-Authenticate: Bearer on 401).
void ReplyError(httplib::Response& res, const absl::Status& status);
// 200 with `message` in protobuf's JSON mapping, proto field names, every
// field printed.
void ReplyMessage(httplib::Response& res, const google::protobuf::Message& message);
// The answer of a gRPC handler: its message, or its status as an error.
void Reply(httplib::Response& res, const grpc::Status& status,
           const google::protobuf::Message& message);

// Query parameter `name` as an integer >= `min`; `fallback` when absent.
absl::StatusOr<int64_t> IntParam(const httplib::Request& req, const char* name, int64_t fallback,
                                 int64_t min);
// Query parameter `name` as a finite number; `fallback` when absent.
absl::StatusOr<double> DoubleParam(const httplib::Request& req, const char* name, double fallback);
// The route's `index`th capture (digits by the route's pattern) as an id;
// INVALID_ARGUMENT naming `what` when it overflows.
absl::StatusOr<int64_t> PathInt(const httplib::Request& req, int index, const char* what);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_HTTP_REPLY_H_
