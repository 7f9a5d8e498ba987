// KeyframeLogSource: turns a keyframe-log directory into wire keyframes,
// reading each row's image, depth and scan files as it goes, so a replay
// streams a dataset exactly as a robot would send it.
// Thread-safety: none; one reader at a time.
#ifndef LOOPMAP_CLIENT_KEYFRAME_LOG_SOURCE_H_
#define LOOPMAP_CLIENT_KEYFRAME_LOG_SOURCE_H_

#include <filesystem>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/keyframe_log.h"
#include "loopmap/v1/map_service.pb.h"

namespace loopmap {

class KeyframeLogSource {
 public:
  static absl::StatusOr<KeyframeLogSource> Open(const std::filesystem::path& dir, std::string map,
                                                std::string robot_id, bool panoramic = true);

  size_t size() const { return rows_.size(); }
  const std::vector<KeyframeLogRow>& rows() const { return rows_; }
  // Fills keyframe `i`; errors name the file that could not be read.
  absl::Status Fill(size_t i, v1::Keyframe* keyframe) const;

 private:
  KeyframeLogSource(std::filesystem::path dir, std::string map, std::string robot_id,
                    std::vector<KeyframeLogRow> rows, bool panoramic)
      : panoramic_(panoramic),
        dir_(std::move(dir)),
        map_(std::move(map)),
        robot_id_(std::move(robot_id)),
        rows_(std::move(rows)) {}

  bool panoramic_;
  std::filesystem::path dir_;
  std::string map_;
  std::string robot_id_;
  std::vector<KeyframeLogRow> rows_;
};

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_KEYFRAME_LOG_SOURCE_H_
