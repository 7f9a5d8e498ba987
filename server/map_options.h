// Per-map options: chosen at CreateMap, stored with the map as text
// ("framework=bayes"), applied over the server's engine options whenever the
// map is opened. Unknown keys or values in a stored map are DATA_LOSS (the
// map was written by a newer server); in a request, INVALID_ARGUMENT naming
// the field.
#ifndef LOOPMAP_SERVER_MAP_OPTIONS_H_
#define LOOPMAP_SERVER_MAP_OPTIONS_H_

#include <string>

#include "absl/status/statusor.h"
#include "core/engine/engine_options.h"
#include "loopmap/v1/map_service.pb.h"

namespace loopmap {

// The stored text of a request's options; INVALID_ARGUMENT for an unknown
// framework value.
absl::StatusOr<std::string> MapOptionsText(const v1::MapOptions& options);
absl::StatusOr<v1::MapOptions> ParseMapOptions(const std::string& text);
// `base` with the map's stored options applied.
absl::StatusOr<EngineOptions> ApplyMapOptions(const EngineOptions& base, const std::string& text);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_MAP_OPTIONS_H_
