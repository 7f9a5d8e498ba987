// libFuzzer target for keyframe request validation: the bytes of a
// StreamKeyframes message from a robot, parsed as loopmap.v1.Keyframe,
// converted (FromProto) and prepared (PrepareKeyframe), then processed into
// the first node of an empty map (ComputeKeyframeEdit), exactly the path a
// received keyframe takes before the map's writer commits it.
//
// Invariants: never crashes, leaks or over-allocates; a refusal is
// INVALID_ARGUMENT naming the keyframe ("keyframe N of robot ..."); anything
// accepted passed ValidateKeyframeInput, has a BGR image iff it carried image
// bytes or claimed to be panoramic, and a depth vector as wide as the image.
//
// The decoded-pixel limit is lowered to 4 Mi pixels (default 64 Mi) so one
// input costs milliseconds; the limit itself is covered by image_codec tests.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "absl/strings/match.h"
#include "core/engine/engine_options.h"
#include "core/engine/keyframe_processor.h"
#include "core/engine/map_state.h"
#include "core/engine/prepare_keyframe.h"
#include "google/protobuf/stubs/logging.h"
#include "loopmap/v1/map_service.pb.h"
#include "server/proto_convert.h"

namespace {

const loopmap::EngineOptions& Options() {
  static const loopmap::EngineOptions* options = [] {
    auto* o = new loopmap::EngineOptions;
    o->decode.max_pixels = int64_t{4} << 20;
    return o;
  }();
  return *options;
}

void Check(bool condition) {
  if (!condition) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // Invalid UTF-8 in string fields is an expected parse failure, not news.
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  loopmap::v1::Keyframe keyframe;
  if (!keyframe.ParseFromArray(data, static_cast<int>(size))) return 0;
  const loopmap::KeyframeInput input = loopmap::FromProto(keyframe);
  const absl::Status valid = loopmap::ValidateKeyframeInput(input, Options());
  absl::StatusOr<loopmap::PreparedKeyframe> prepared = loopmap::PrepareKeyframe(input, Options());
  if (!prepared.ok()) {
    Check(prepared.status().code() == absl::StatusCode::kInvalidArgument);
    Check(absl::StartsWith(prepared.status().message(), "keyframe "));
    return 0;
  }
  Check(valid.ok());
  const bool has_image = !input.image.empty() || input.panoramic;
  Check(prepared->image.empty() != has_image);
  Check(prepared->features.has_value() == has_image);
  if (has_image) {
    Check(prepared->image.type() == CV_8UC3);
    Check(input.depth.empty() || static_cast<int>(input.depth.size()) == prepared->image.cols);
  }

  // The first keyframe of an empty map: a node at the origin, no closure.
  const loopmap::MapState state(loopmap::MapId(1), "fuzz");
  absl::StatusOr<loopmap::ComputedEdit> edit =
      loopmap::ComputeKeyframeEdit(state, *prepared, Options(), /*now_micros=*/1);
  if (edit.ok()) {
    Check(edit->edit.node.id.value() == 0);
    Check(edit->edit.node.seq == input.seq);
    Check(!edit->edit.closure.has_value());
  } else {
    Check(edit.status().code() == absl::StatusCode::kInvalidArgument);
  }
  return 0;
}
