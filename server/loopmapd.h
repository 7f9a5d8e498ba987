// The loopmapd process: its flags and its lifetime, shared by the loopmapd
// binary and by tests/testing/faulty_loopmapd (the same server with a fault
// injector that kills it at a named point).
//
// RunLoopmapd opens (creating and migrating) the SQLite map database, serves
// MapService, TokenService and the standard gRPC health service, and on
// SIGTERM/SIGINT stops accepting calls, lets in-flight commits finish, and
// closes the database. Auth is on unless --no-auth: a database without tokens
// gets its first admin token in DB.admin-token (first_admin_token.h).
#ifndef LOOPMAP_SERVER_LOOPMAPD_H_
#define LOOPMAP_SERVER_LOOPMAPD_H_

#include <string>

#include "absl/status/status.h"
#include "base/fault_injection.h"
#include "server/map_session.h"
#include "storage/sqlite/sqlite_map_store.h"

namespace CLI {
class App;
}  // namespace CLI

namespace loopmap {

struct LoopmapdConfig {
  std::string db;  // Required.
  std::string listen = "127.0.0.1:50051";
  SqliteOptions::Synchronous sync = SqliteOptions::Synchronous::kFull;
  MapSessionOptions session;
  bool auth = true;       // --no-auth turns it off (loopback only).
  bool insecure = false;  // Allows a non-loopback address without TLS or auth.
  std::string tls_cert;   // PEM files; both or neither.
  std::string tls_key;
  std::string http;  // HOST:PORT of the HTTP surface (http_api.h); empty: none.
};

// Where loopmapd may listen: a non-loopback address needs TLS and auth, or
// --insecure. INVALID_ARGUMENT naming the flag otherwise.
absl::Status CheckListenPolicy(const LoopmapdConfig& config);

// "127.0.0.1:P", "127.x.y.z:P", "localhost:P", "[::1]:P" and "unix:PATH".
bool IsLoopbackAddress(const std::string& address);

// Declares every loopmapd flag on `app`, bound to `config`; --help shows
// config's current values as the defaults. Malformed or out-of-range values
// are errors naming the flag.
void AddLoopmapdFlags(CLI::App& app, LoopmapdConfig& config);

// Serves until SIGTERM or SIGINT; returns the process exit code (0 after a
// clean stop, 1 when the database cannot be opened or the port bound).
// `faults` is handed to the store and every map session; not owned, may be
// null, must outlive the call.
int RunLoopmapd(const LoopmapdConfig& config, FaultInjector* faults);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_LOOPMAPD_H_
