#include "server/http_reply.h"

#include <cmath>
#include <string>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "google/protobuf/util/json_util.h"
#include "nlohmann/json.hpp"

namespace loopmap {

namespace {

absl::Status FromGrpcStatus(const grpc::Status& status) {
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

}  // namespace

int HttpStatus(absl::StatusCode code) {
  switch (code) {
    case absl::StatusCode::kOk:
      return 200;
    case absl::StatusCode::kInvalidArgument:
    case absl::StatusCode::kOutOfRange:
      return 400;
    case absl::StatusCode::kUnauthenticated:
      return 401;
    case absl::StatusCode::kPermissionDenied:
      return 403;
    case absl::StatusCode::kNotFound:
      return 404;
    case absl::StatusCode::kAlreadyExists:
    case absl::StatusCode::kFailedPrecondition:
    case absl::StatusCode::kAborted:
      return 409;
    case absl::StatusCode::kUnavailable:
      return 503;
    default:
      return 500;
  }
}

void ReplyError(httplib::Response& res, const absl::Status& status) {
  res.status = HttpStatus(status.code());
  const nlohmann::json body = {{"code", absl::StatusCodeToString(status.code())},
                               {"error", std::string(status.message())}};
  res.set_content(body.dump(), "application/json");
  if (status.code() == absl::StatusCode::kUnauthenticated) {
    res.set_header("WWW-Authenticate", "Bearer");
  }
}

void ReplyMessage(httplib::Response& res, const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string json;
  if (!google::protobuf::util::MessageToJsonString(message, &json, options).ok()) {
    ReplyError(res, absl::InternalError("could not print the answer as JSON"));
    return;
  }
  res.status = 200;
  res.set_content(json, "application/json");
}

void Reply(httplib::Response& res, const grpc::Status& status,
           const google::protobuf::Message& message) {
  if (!status.ok()) {
    ReplyError(res, FromGrpcStatus(status));
  } else {
    ReplyMessage(res, message);
  }
}

absl::StatusOr<int64_t> IntParam(const httplib::Request& req, const char* name, int64_t fallback,
                                 int64_t min) {
  if (!req.has_param(name)) return fallback;
  int64_t value = 0;
  const std::string text = req.get_param_value(name);
  if (!absl::SimpleAtoi(text, &value) || value < min) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, " must be an integer >= ", min, ", got \"", text, "\""));
  }
  return value;
}

absl::StatusOr<double> DoubleParam(const httplib::Request& req, const char* name, double fallback) {
  if (!req.has_param(name)) return fallback;
  double value = 0;
  const std::string text = req.get_param_value(name);
  if (!absl::SimpleAtod(text, &value) || !std::isfinite(value)) {
    return absl::InvalidArgumentError(absl::StrCat(name, " must be a number, got \"", text, "\""));
  }
  return value;
}

absl::StatusOr<int64_t> PathInt(const httplib::Request& req, int index, const char* what) {
  int64_t value = 0;
  if (!absl::SimpleAtoi(std::string(req.matches[index]), &value)) {
    return absl::InvalidArgumentError(absl::StrCat(what, " is not a 64-bit integer"));
  }
  return value;
}

}  // namespace loopmap
