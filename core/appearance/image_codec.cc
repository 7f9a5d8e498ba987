#include "core/appearance/image_codec.h"

#include <algorithm>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"

namespace loopmap {
namespace {

enum class Format { kJpeg, kPng };

struct Dimensions {
  int64_t width = 0;
  int64_t height = 0;
};

constexpr unsigned char kPngMagic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

uint32_t BigEndian16(const unsigned char* p) { return (uint32_t{p[0]} << 8) | p[1]; }
uint32_t BigEndian32(const unsigned char* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | p[3];
}

std::string LeadingBytesHex(std::string_view bytes) {
  std::string hex;
  for (size_t i = 0; i < std::min<size_t>(bytes.size(), 8); ++i) {
    absl::StrAppendFormat(&hex, "%s%02x", i ? " " : "", static_cast<unsigned char>(bytes[i]));
  }
  return hex;
}

// True iff `needle` occurs in the last `window` bytes of `bytes`.
bool EndsNear(std::string_view bytes, std::string_view needle, size_t window) {
  const size_t from = bytes.size() > window ? bytes.size() - window : 0;
  return bytes.substr(from).find(needle) != std::string_view::npos;
}

// Width and height from the JPEG frame header (SOFn), walking the marker
// segments that precede it.
absl::StatusOr<Dimensions> JpegDimensions(std::string_view bytes) {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t size = bytes.size();
  size_t pos = 2;  // After SOI.
  while (true) {
    if (pos >= size || p[pos] != 0xff) break;
    while (pos < size && p[pos] == 0xff) ++pos;  // Marker prefix and fill bytes.
    if (pos >= size) break;
    const unsigned char marker = p[pos++];
    if (marker == 0x01 || (marker >= 0xd0 && marker <= 0xd8)) continue;  // No length field.
    if (marker == 0xd9 || marker == 0xda) {
      return absl::InvalidArgumentError("JPEG has no frame header before its image data");
    }
    if (pos + 2 > size) break;
    const uint32_t length = BigEndian16(p + pos);
    if (length < 2 || pos + length > size) break;
    const bool is_sof =
        marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
    if (is_sof) {
      if (length < 7) break;
      return Dimensions{BigEndian16(p + pos + 5), BigEndian16(p + pos + 3)};
    }
    pos += length;
  }
  return absl::InvalidArgumentError("JPEG header is malformed or truncated");
}

absl::StatusOr<Dimensions> PngDimensions(std::string_view bytes) {
  // Signature, then the IHDR chunk: length, "IHDR", width, height.
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  if (bytes.size() < 24 || std::memcmp(p + 12, "IHDR", 4) != 0) {
    return absl::InvalidArgumentError("PNG header is malformed or truncated (no IHDR chunk)");
  }
  return Dimensions{BigEndian32(p + 16), BigEndian32(p + 20)};
}

}  // namespace

absl::Status ImageDecodeOptions::Validate() const {
  if (max_bytes == 0 || max_bytes > (size_t{1} << 30)) {
    return absl::InvalidArgumentError(
        absl::StrCat("ImageDecodeOptions.max_bytes must be in (0, 1 GiB], got ", max_bytes));
  }
  if (max_pixels <= 0 || max_pixels > (int64_t{1} << 30)) {
    return absl::InvalidArgumentError(
        absl::StrCat("ImageDecodeOptions.max_pixels must be in (0, 2^30], got ", max_pixels));
  }
  return absl::OkStatus();
}

absl::StatusOr<cv::Mat> DecodeImage(std::string_view encoded_bytes,
                                    const ImageDecodeOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (encoded_bytes.empty()) return absl::InvalidArgumentError("image bytes are empty");
  if (encoded_bytes.size() > options.max_bytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        "image is ", encoded_bytes.size(), " bytes, over the limit of ", options.max_bytes));
  }

  Format format;
  if (encoded_bytes.size() >= 3 && encoded_bytes.substr(0, 3) == "\xff\xd8\xff") {
    format = Format::kJpeg;
  } else if (encoded_bytes.size() >= 8 && std::memcmp(encoded_bytes.data(), kPngMagic, 8) == 0) {
    format = Format::kPng;
  } else {
    return absl::InvalidArgumentError(absl::StrCat(
        "image is neither JPEG nor PNG (first bytes: ", LeadingBytesHex(encoded_bytes), ")"));
  }
  const char* name = format == Format::kJpeg ? "JPEG" : "PNG";

  absl::StatusOr<Dimensions> dims =
      format == Format::kJpeg ? JpegDimensions(encoded_bytes) : PngDimensions(encoded_bytes);
  if (!dims.ok()) return dims.status();
  if (dims->width <= 0 || dims->height <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, " declares a ", dims->width, "x", dims->height, " image"));
  }
  if (dims->width * dims->height > options.max_pixels) {
    return absl::InvalidArgumentError(absl::StrCat(name, " is ", dims->width, "x", dims->height,
                                                   " pixels, over the limit of ",
                                                   options.max_pixels));
  }
  // Decoders paint missing data grey instead of failing; a signature of a half
  // grey image would silently poison loop detection.
  const bool complete = format == Format::kJpeg
                            ? EndsNear(encoded_bytes, std::string_view("\xff\xd9", 2), 32)
                            : EndsNear(encoded_bytes, "IEND", 16);
  if (!complete) {
    return absl::InvalidArgumentError(absl::StrCat(name, " is truncated (no end-of-image marker)"));
  }

  cv::Mat bgr;
  try {
    const cv::Mat buffer(1, static_cast<int>(encoded_bytes.size()), CV_8UC1,
                         const_cast<char*>(encoded_bytes.data()));
    bgr = cv::imdecode(buffer, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const cv::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(name, " could not be decoded: ", e.what()));
  }
  if (bgr.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(name, " could not be decoded (corrupt data)"));
  }
  if (bgr.type() != CV_8UC3) {
    return absl::InternalError(
        absl::StrCat("imdecode returned type ", bgr.type(), " instead of CV_8UC3"));
  }
  return bgr;
}

}  // namespace loopmap
