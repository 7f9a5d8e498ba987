#include "core/verification/feature_codec.h"

#include <array>
#include <bit>
#include <cstddef>
#include <cstring>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace loopmap {
namespace {

constexpr size_t kHeaderBytes = 18;
constexpr size_t kKeypointBytes = 13;
constexpr size_t kCrcBytes = 4;

constexpr std::array<uint32_t, 256> MakeCrcTable() {
  std::array<uint32_t, 256> table{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}
constexpr std::array<uint32_t, 256> kCrcTable = MakeCrcTable();

void PutU16(std::string& out, uint16_t v) {
  out.push_back(static_cast<char>(v & 0xFF));
  out.push_back(static_cast<char>(v >> 8));
}
void PutU32(std::string& out, uint32_t v) {
  for (int shift = 0; shift < 32; shift += 8) out.push_back(static_cast<char>((v >> shift) & 0xFF));
}
void PutF32(std::string& out, float v) { PutU32(out, std::bit_cast<uint32_t>(v)); }

// Bounds are checked once up front by the caller; these only assemble bytes.
uint16_t GetU16(const unsigned char* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
uint32_t GetU32(const unsigned char* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}
float GetF32(const unsigned char* p) { return std::bit_cast<float>(GetU32(p)); }

absl::Status Corrupt(absl::string_view why) {
  return absl::DataLossError(absl::StrCat("corrupt feature blob: ", why));
}

// Descriptor element bytes on the wire are little-endian; ORB bytes need no
// conversion, SIFT floats are converted element by element on big-endian hosts.
void AppendDescriptorRow(std::string& out, const cv::Mat& descriptors, int row) {
  const unsigned char* p = descriptors.ptr<unsigned char>(row);
  const size_t bytes = descriptors.cols * descriptors.elemSize();
  if (descriptors.depth() == CV_32F && std::endian::native != std::endian::little) {
    const float* f = descriptors.ptr<float>(row);
    for (int c = 0; c < descriptors.cols; ++c) PutF32(out, f[c]);
    return;
  }
  out.append(reinterpret_cast<const char*>(p), bytes);
}

void ReadDescriptorRow(const unsigned char* in, cv::Mat& descriptors, int row) {
  if (descriptors.depth() == CV_32F && std::endian::native != std::endian::little) {
    float* f = descriptors.ptr<float>(row);
    for (int c = 0; c < descriptors.cols; ++c) f[c] = GetF32(in + 4 * c);
    return;
  }
  std::memcpy(descriptors.ptr<unsigned char>(row), in, descriptors.cols * descriptors.elemSize());
}

}  // namespace

uint32_t FeatureBlobCrc32(std::string_view bytes) {
  uint32_t c = 0xFFFFFFFFu;
  for (unsigned char byte : bytes) c = kCrcTable[(c ^ byte) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::string EncodeFeatures(const ImageFeatures& features) {
  const int n = static_cast<int>(features.keypoints.size());
  const cv::Mat& d = features.descriptors;
  const int cols = d.cols;
  std::string out;
  out.reserve(kHeaderBytes + n * (kKeypointBytes + cols * d.elemSize()) + kCrcBytes);
  out.push_back(static_cast<char>(kFeatureCodecVersion));
  out.push_back(static_cast<char>(features.kind));
  out.push_back(static_cast<char>(d.depth()));
  out.push_back(0);
  PutU32(out, static_cast<uint32_t>(features.image_width));
  PutU32(out, static_cast<uint32_t>(features.image_height));
  PutU32(out, static_cast<uint32_t>(n));
  PutU16(out, static_cast<uint16_t>(cols));
  for (const FeaturePoint& p : features.keypoints) {
    PutF32(out, p.u);
    PutF32(out, p.v);
    PutF32(out, p.angle_deg);
    out.push_back(static_cast<char>(static_cast<int8_t>(p.octave)));
  }
  for (int row = 0; row < std::min(n, d.rows); ++row) AppendDescriptorRow(out, d, row);
  PutU32(out, FeatureBlobCrc32(out));
  return out;
}

absl::StatusOr<ImageFeatures> DecodeFeatures(std::string_view bytes) {
  if (bytes.size() < kHeaderBytes + kCrcBytes) {
    return Corrupt(absl::StrCat(bytes.size(), " bytes is shorter than the header"));
  }
  const auto* in = reinterpret_cast<const unsigned char*>(bytes.data());
  const uint8_t version = in[0];
  if (version == 0) return Corrupt("version 0");
  if (version > kFeatureCodecVersion) {
    return absl::FailedPreconditionError(absl::StrCat(
        "feature blob has version ", version, "; this binary reads up to ", kFeatureCodecVersion));
  }
  const std::string_view body = bytes.substr(0, bytes.size() - kCrcBytes);
  if (FeatureBlobCrc32(body) != GetU32(in + body.size())) return Corrupt("checksum mismatch");

  const uint8_t kind = in[1], depth = in[2], reserved = in[3];
  const uint32_t width = GetU32(in + 4), height = GetU32(in + 8), n = GetU32(in + 12);
  const uint16_t cols = GetU16(in + 16);
  size_t elem_size = 0;
  if (kind == static_cast<uint8_t>(DescriptorKind::kOrb) && depth == CV_8U) {
    elem_size = 1;
  } else if (kind == static_cast<uint8_t>(DescriptorKind::kSift) && depth == CV_32F) {
    elem_size = 4;
  } else {
    return Corrupt(absl::StrCat("kind ", kind, " with descriptor depth ", depth));
  }
  if (reserved != 0) return Corrupt("reserved byte is not zero");
  if (width == 0 || height == 0 || width > (1u << 30) || height > (1u << 30)) {
    return Corrupt(absl::StrCat("image size ", width, "x", height));
  }
  // All sizes are bounded by the input length before anything is allocated.
  const size_t row_bytes = kKeypointBytes + static_cast<size_t>(cols) * elem_size;
  const size_t payload = bytes.size() - kHeaderBytes - kCrcBytes;
  if (payload % row_bytes != 0 || payload / row_bytes != n) {
    return Corrupt(absl::StrCat(n, " keypoints of ", row_bytes, " bytes do not fill ", payload,
                                " payload bytes"));
  }

  ImageFeatures features;
  features.kind = static_cast<DescriptorKind>(kind);
  features.image_width = static_cast<int>(width);
  features.image_height = static_cast<int>(height);
  features.keypoints.resize(n);
  const unsigned char* p = in + kHeaderBytes;
  for (uint32_t i = 0; i < n; ++i, p += kKeypointBytes) {
    features.keypoints[i] = {GetF32(p), GetF32(p + 4), GetF32(p + 8),
                             static_cast<int>(static_cast<int8_t>(p[12]))};
  }
  features.descriptors.create(static_cast<int>(n), cols, depth);
  for (uint32_t i = 0; i < n; ++i, p += cols * elem_size) {
    ReadDescriptorRow(p, features.descriptors, static_cast<int>(i));
  }
  if (absl::Status valid = ValidateImageFeatures(features); !valid.ok()) {
    return Corrupt(valid.message());
  }
  return features;
}

}  // namespace loopmap
