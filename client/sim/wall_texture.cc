#include "client/sim/wall_texture.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "client/sim/sim_random.h"
#include "opencv2/imgproc.hpp"

namespace loopmap::sim {
namespace {

// A saturated, clearly distinguishable colour: random hue, high saturation,
// mid-to-high value. Greys would give ORB corners but little for colour-blind
// Haar signatures to tell apart.
cv::Scalar RandomColour(SimRandom& rng) {
  const double h = rng.Uniform(0.0, 6.0);
  const double s = rng.Uniform(0.45, 1.0);
  const double v = rng.Uniform(0.25, 1.0);
  const double c = v * s;
  const double x = c * (1.0 - std::abs(std::fmod(h, 2.0) - 1.0));
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(h)) {
    case 0:
      r = c, g = x;
      break;
    case 1:
      r = x, g = c;
      break;
    case 2:
      g = c, b = x;
      break;
    case 3:
      g = x, b = c;
      break;
    case 4:
      r = x, b = c;
      break;
    default:
      r = c, b = x;
      break;
  }
  const double m = v - c;
  return cv::Scalar(255 * (b + m), 255 * (g + m), 255 * (r + m));
}

cv::Rect RandomRect(SimRandom& rng, const cv::Size& size, double min_px, double max_px) {
  const int w = static_cast<int>(rng.Uniform(min_px, max_px));
  const int h = static_cast<int>(rng.Uniform(min_px, max_px));
  const int x = rng.UniformInt(-w / 2, size.width - w / 2);
  const int y = rng.UniformInt(-h / 2, size.height - h / 2);
  return cv::Rect(x, y, std::max(w, 2), std::max(h, 2));
}

// Alternating bands inside a rectangle: strong, regular edges at one scale.
void DrawStripePatch(cv::Mat& image, SimRandom& rng, double ppm) {
  const cv::Rect patch =
      RandomRect(rng, image.size(), 0.3 * ppm, 1.0 * ppm) & cv::Rect(0, 0, image.cols, image.rows);
  if (patch.area() == 0) return;
  cv::Mat roi = image(patch);
  const cv::Scalar a = RandomColour(rng), b = RandomColour(rng);
  const int band = std::max(2, static_cast<int>(rng.Uniform(0.04, 0.15) * ppm));
  const int orientation = rng.UniformInt(0, 2);  // Vertical, horizontal, diagonal.
  for (int y = 0; y < roi.rows; ++y) {
    for (int x = 0; x < roi.cols; ++x) {
      const int t = orientation == 0 ? x : orientation == 1 ? y : x + y;
      const cv::Scalar& c = (t / band) % 2 == 0 ? a : b;
      roi.at<cv::Vec3b>(y, x) =
          cv::Vec3b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]),
                    cv::saturate_cast<uchar>(c[2]));
    }
  }
}

// A small checkerboard: the densest source of well-localised corners.
void DrawChecker(cv::Mat& image, SimRandom& rng, double ppm) {
  const int cell = std::max(3, static_cast<int>(rng.Uniform(0.05, 0.12) * ppm));
  const int n = rng.UniformInt(2, 4);
  const int x0 = rng.UniformInt(0, image.cols - 1), y0 = rng.UniformInt(0, image.rows - 1);
  const cv::Scalar a = RandomColour(rng), b = RandomColour(rng);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      cv::rectangle(image, cv::Rect(x0 + i * cell, y0 + j * cell, cell, cell),
                    (i + j) % 2 == 0 ? a : b, cv::FILLED);
    }
  }
}

void Paint(cv::Mat& image, SimRandom& rng, double ppm) {
  // Base panels: a few wide vertical sections of different colours give each
  // texture a distinctive coarse layout (what low-order Haar terms see).
  int x = 0;
  while (x < image.cols) {
    const int w = static_cast<int>(rng.Uniform(0.8, 2.5) * ppm);
    cv::rectangle(image, cv::Rect(x, 0, w, image.rows), RandomColour(rng), cv::FILLED);
    x += w;
  }
  // A skirting band and a mid-height band, broken per panel, as real walls have.
  const int skirting = static_cast<int>(rng.Uniform(0.08, 0.2) * ppm);
  cv::rectangle(image, cv::Rect(0, image.rows - skirting, image.cols, skirting), RandomColour(rng),
                cv::FILLED);

  const int large = rng.UniformInt(4, 7);
  for (int i = 0; i < large; ++i) {
    const cv::Rect r = RandomRect(rng, image.size(), 0.3 * ppm, 1.3 * ppm);
    cv::rectangle(image, r, RandomColour(rng), cv::FILLED);
    if (rng.Uniform() < 0.5) {
      cv::rectangle(image, r, RandomColour(rng), std::max(2, static_cast<int>(0.03 * ppm)));
    }
  }
  const int stripes = rng.UniformInt(2, 4);
  for (int i = 0; i < stripes; ++i) DrawStripePatch(image, rng, ppm);
  const int blobs = rng.UniformInt(8, 14);
  for (int i = 0; i < blobs; ++i) {
    const cv::Point centre(rng.UniformInt(0, image.cols - 1), rng.UniformInt(0, image.rows - 1));
    const cv::Size axes(static_cast<int>(rng.Uniform(0.05, 0.3) * ppm),
                        static_cast<int>(rng.Uniform(0.05, 0.3) * ppm));
    cv::ellipse(image, centre, axes, rng.Uniform(0, 180), 0, 360, RandomColour(rng), cv::FILLED,
                cv::LINE_AA);
  }
  const int checkers = rng.UniformInt(3, 6);
  for (int i = 0; i < checkers; ++i) DrawChecker(image, rng, ppm);
  const int tiles = rng.UniformInt(20, 35);
  for (int i = 0; i < tiles; ++i) {
    cv::rectangle(image, RandomRect(rng, image.size(), 0.05 * ppm, 0.15 * ppm), RandomColour(rng),
                  cv::FILLED);
  }
}

}  // namespace

absl::Status WallTextureOptions::Validate() const {
  if (!(width_m > 0.0) || !(height_m > 0.0) || !(pixels_per_metre > 0.0)) {
    return absl::InvalidArgumentError(
        "WallTextureOptions: width_m, height_m and pixels_per_metre must be positive");
  }
  if (width_m * pixels_per_metre < 16 || height_m * pixels_per_metre < 16 ||
      width_m * height_m * pixels_per_metre * pixels_per_metre > 16e6) {
    return absl::InvalidArgumentError(
        "WallTextureOptions: texture must be at least 16x16 and at most 16 Mpixel");
  }
  return absl::OkStatus();
}

WallTexture::WallTexture(WallTextureOptions options, std::vector<cv::Mat> levels)
    : options_(options), levels_(std::move(levels)), mean_bgr_(cv::mean(levels_.front())) {}

WallTexture WallTexture::Generate(uint64_t seed, const WallTextureOptions& options) {
  const double ppm = options.pixels_per_metre;
  cv::Mat image(static_cast<int>(std::lround(options.height_m * ppm)),
                static_cast<int>(std::lround(options.width_m * ppm)), CV_8UC3);
  SimRandom rng(seed);
  Paint(image, rng, ppm);
  std::vector<cv::Mat> levels = {image};
  while (std::min(levels.back().cols, levels.back().rows) >= 4) {
    cv::Mat down;
    // pyrDown's 5x5 Gaussian is the area filter that keeps far walls from aliasing.
    cv::pyrDown(levels.back(), down);
    levels.push_back(down);
  }
  return WallTexture(options, std::move(levels));
}

cv::Vec3f WallTexture::SampleLevel(int level, double u_px, double v_px) const {
  const cv::Mat& m = levels_[level];
  // u_px, v_px are finest-level pixel coordinates; pixel centres at +0.5.
  const double u = u_px * m.cols / levels_.front().cols - 0.5;
  const double v = std::clamp(v_px * m.rows / levels_.front().rows - 0.5, 0.0, m.rows - 1.0);
  const int u0 = static_cast<int>(std::floor(u));
  const int v0 = static_cast<int>(std::floor(v));
  const float fu = static_cast<float>(u - u0), fv = static_cast<float>(v - v0);
  // Horizontal wrap matches Sample()'s "s wraps every width_m".
  const int ua = ((u0 % m.cols) + m.cols) % m.cols;
  const int ub = (ua + 1) % m.cols;
  const int va = v0, vb = std::min(v0 + 1, m.rows - 1);
  const cv::Vec3b* row_a = m.ptr<cv::Vec3b>(va);
  const cv::Vec3b* row_b = m.ptr<cv::Vec3b>(vb);
  cv::Vec3f out;
  for (int c = 0; c < 3; ++c) {
    const float top = row_a[ua][c] + fu * (row_a[ub][c] - row_a[ua][c]);
    const float bottom = row_b[ua][c] + fu * (row_b[ub][c] - row_b[ua][c]);
    out[c] = top + fv * (bottom - top);
  }
  return out;
}

cv::Vec3f WallTexture::Sample(double s_m, double z_m, double footprint_m) const {
  const double ppm = options_.pixels_per_metre;
  const double width_px = levels_.front().cols;
  double u = std::fmod(s_m * ppm, width_px);
  if (u < 0) u += width_px;
  const double v = (options_.height_m - std::clamp(z_m, 0.0, options_.height_m)) * ppm;
  // Trilinear: blend the two pyramid levels bracketing the footprint.
  const double lod = std::log2(std::max(footprint_m * ppm, 1.0));
  const int last = static_cast<int>(levels_.size()) - 1;
  const int level = std::min(static_cast<int>(lod), last);
  if (level == last) return SampleLevel(last, u, v);
  const float t = static_cast<float>(lod - level);
  const cv::Vec3f fine = SampleLevel(level, u, v);
  if (t < 1e-3f) return fine;
  return fine + t * (SampleLevel(level + 1, u, v) - fine);
}

}  // namespace loopmap::sim
