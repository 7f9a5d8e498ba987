// Token secrets: generated from OpenSSL's CSPRNG and stored only as SHA-256.
//
// A secret is "lm_" followed by 64 hex digits (32 random bytes): long enough
// that guessing is hopeless, so a plain hash (no salt, no stretching) is the
// right store: lookup by hash is one index probe per call.
#ifndef LOOPMAP_SERVER_AUTH_TOKEN_SECRET_H_
#define LOOPMAP_SERVER_AUTH_TOKEN_SECRET_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace loopmap {

// INTERNAL when OpenSSL cannot produce random bytes.
absl::StatusOr<std::string> NewTokenSecret();

// SHA-256 of `bytes` as 64 lowercase hex digits.
std::string Sha256Hex(absl::string_view bytes);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_AUTH_TOKEN_SECRET_H_
