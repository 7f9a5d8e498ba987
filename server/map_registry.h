// MapRegistry: map name -> open MapSession, opened lazily on first use.
//
// Different maps progress in parallel, each with its own writer thread.
// Thread-safety: all methods are safe from any thread.
#ifndef LOOPMAP_SERVER_MAP_REGISTRY_H_
#define LOOPMAP_SERVER_MAP_REGISTRY_H_

#include <memory>
#include <mutex>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "base/clock.h"
#include "server/map_session.h"
#include "storage/map_store.h"

namespace loopmap {

class MapRegistry {
 public:
  MapRegistry(MapStore* store, MapSessionOptions options, const Clock* clock)
      : store_(store), options_(std::move(options)), clock_(clock) {}
  ~MapRegistry() { CloseAll(); }

  // NOT_FOUND names the map.
  absl::StatusOr<std::shared_ptr<MapSession>> Get(const std::string& name);
  MapStore* store() const { return store_; }
  const MapSessionOptions& options() const { return options_; }

  // Stops the map's session (after what was queued) and deletes the map from
  // the store; no Get() can reopen it meanwhile. Returns the map as it was.
  // NOT_FOUND for an unknown map.
  absl::StatusOr<std::pair<MapRecord, MapSummary>> Delete(const std::string& name);

  // Drains and stops every session; later Get()s fail UNAVAILABLE.
  void CloseAll();

 private:
  absl::StatusOr<std::shared_ptr<MapSession>> GetLocked(const std::string& name)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  MapStore* const store_;
  const MapSessionOptions options_;
  const Clock* const clock_;
  std::mutex mu_;
  bool closed_ ABSL_GUARDED_BY(mu_) = false;
  absl::flat_hash_map<std::string, std::shared_ptr<MapSession>> sessions_ ABSL_GUARDED_BY(mu_);
};

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_MAP_REGISTRY_H_
