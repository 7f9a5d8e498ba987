#include "server/map_registry.h"

#include <vector>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "server/map_options.h"

namespace loopmap {

absl::StatusOr<std::shared_ptr<MapSession>> MapRegistry::Get(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  return GetLocked(name);
}

absl::StatusOr<std::shared_ptr<MapSession>> MapRegistry::GetLocked(const std::string& name) {
  if (closed_) return absl::UnavailableError("loopmapd is shutting down");
  auto it = sessions_.find(name);
  if (it != sessions_.end()) return it->second;
  // Opening loads the map; holding the lock meanwhile keeps two streams from
  // opening the same map twice, at the cost of serialising first opens.
  LM_ASSIGN_OR_RETURN(MapRecord map, store_->GetMap(name));
  MapSessionOptions options = options_;
  LM_ASSIGN_OR_RETURN(options.engine, ApplyMapOptions(options_.engine, map.options));
  LM_ASSIGN_OR_RETURN(std::unique_ptr<MapSession> session,
                      MapSession::Open(store_, map, options, clock_));
  std::shared_ptr<MapSession> shared = std::move(session);
  sessions_.emplace(name, shared);
  return shared;
}

absl::StatusOr<std::pair<MapRecord, MapSummary>> MapRegistry::Delete(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  // Opened if it was not, for what it held; streams holding the session are
  // refused from its Close() on (UNAVAILABLE).
  LM_ASSIGN_OR_RETURN(std::shared_ptr<MapSession> session, GetLocked(name));
  session->Close();
  sessions_.erase(name);
  const MapSummary summary = session->summary();
  LM_RETURN_IF_ERROR(store_->DeleteMap(session->map().id));
  return std::make_pair(session->map(), summary);
}

void MapRegistry::CloseAll() {
  std::vector<std::shared_ptr<MapSession>> sessions;
  {
    std::lock_guard<std::mutex> lock(mu_);
    closed_ = true;
    for (auto& [name, session] : sessions_) sessions.push_back(session);
    sessions_.clear();
  }
  for (auto& session : sessions) session->Close();
}

}  // namespace loopmap
