#include "vtb/perception/stereo_matcher.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "vtb/core/error.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/core/output_path.hpp"

namespace vtb::perception {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError(what);
}

int sgbm_mode(const std::string& mode) {
  if (mode == "sgbm") return cv::StereoSGBM::MODE_SGBM;
  if (mode == "hh") return cv::StereoSGBM::MODE_HH;
  if (mode == "3way") return cv::StereoSGBM::MODE_SGBM_3WAY;
  throw InputError(fmt::format("mode must be sgbm, hh or 3way (got '{}')", mode));
}

std::string type_name(const cv::Mat& m) {
  if (m.empty()) return "an empty image";
  return fmt::format("{} channel(s) of depth {}", m.channels(), m.depth());
}

// Row-wise background fill: a pixel without an estimate takes the smaller of the nearest
// estimates to its left and right (the only one where there is one side only).
void fill_rows(cv::Mat& disparity) {
  std::vector<float> left_of(static_cast<std::size_t>(disparity.cols));
  for (int y = 0; y < disparity.rows; ++y) {
    auto* row = disparity.ptr<float>(y);
    float last = kNaN;
    for (int x = 0; x < disparity.cols; ++x) {
      if (!std::isnan(row[x])) last = row[x];
      left_of[static_cast<std::size_t>(x)] = last;
    }
    last = kNaN;
    for (int x = disparity.cols - 1; x >= 0; --x) {
      if (!std::isnan(row[x])) {
        last = row[x];
        continue;
      }
      const float a = left_of[static_cast<std::size_t>(x)];
      if (std::isnan(a)) {
        row[x] = last;
      } else if (std::isnan(last)) {
        row[x] = a;
      } else {
        row[x] = std::min(a, last);
      }
    }
  }
}

}  // namespace

void StereoMatcherOptions::validate() const {
  (void)sgbm_mode(mode);
  require(num_disparities > 0 && num_disparities % 16 == 0,
          fmt::format("num_disparities must be a positive multiple of 16 (got {})", num_disparities));
  require(min_disparity_px >= -1024 && min_disparity_px <= 1024,
          fmt::format("min_disparity_px must lie in [-1024, 1024] (got {})", min_disparity_px));
  require(block_size >= 1 && block_size <= 11 && block_size % 2 == 1,
          fmt::format("block_size must be odd and in [1, 11] (got {})", block_size));
  require(std::isfinite(p1) && std::isfinite(p2) && p1 >= 0.0 && p2 > p1,
          fmt::format("need 0 <= p1 < p2 (got p1 = {}, p2 = {})", p1, p2));
  require(pre_filter_cap >= 1 && pre_filter_cap <= 63,
          fmt::format("pre_filter_cap must lie in [1, 63] (got {})", pre_filter_cap));
  require(uniqueness_percent >= 0 && uniqueness_percent <= 100,
          fmt::format("uniqueness_percent must lie in [0, 100] (got {})", uniqueness_percent));
  require(speckle_window_px >= 0, fmt::format("speckle_window_px must be >= 0 (got {})", speckle_window_px));
  require(speckle_range_px >= 1 || speckle_window_px == 0,
          fmt::format("speckle_range_px must be >= 1 with a speckle window (got {})", speckle_range_px));
  require(lr_max_diff_px >= 0, fmt::format("lr_max_diff_px must be >= 0 (got {})", lr_max_diff_px));
  require(min_texture >= 0.0 && std::isfinite(min_texture),
          fmt::format("min_texture must be >= 0 (got {})", min_texture));
}

StereoMatcher::StereoMatcher(StereoMatcherOptions options) : options_(std::move(options)) { options_.validate(); }

Disparity StereoMatcher::match(const cv::Mat& left, const cv::Mat& right) const {
  if (left.empty() || right.empty()) throw InputError("stereo matching needs two non-empty images");
  if (left.size() != right.size() || left.type() != right.type()) {
    throw InputError(fmt::format("the stereo images differ: left {}x{} with {}, right {}x{} with {}", left.cols,
                                 left.rows, type_name(left), right.cols, right.rows, type_name(right)));
  }
  if (left.type() != CV_8UC1 && left.type() != CV_8UC3) {
    throw InputError(fmt::format("stereo matching takes 8-bit grey or colour images (got {})", type_name(left)));
  }
  const StereoMatcherOptions& o = options_;
  const int channels = left.channels();
  const double block_area = static_cast<double>(o.block_size) * o.block_size;
  const cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(
      o.min_disparity_px, o.num_disparities, o.block_size, static_cast<int>(std::lround(o.p1 * channels * block_area)),
      static_cast<int>(std::lround(o.p2 * channels * block_area)), o.lr_check ? o.lr_max_diff_px : -1,
      o.pre_filter_cap, o.uniqueness_percent, o.speckle_window_px, o.speckle_range_px, sgbm_mode(o.mode));

  // Padding: the matcher gives no estimate for the first min_disparity + num_disparities columns.
  const int pad = o.pad_left ? std::max(0, o.min_disparity_px + o.num_disparities) : 0;
  cv::Mat fixed;  // CV_16S, 16 x disparity; (min_disparity - 1) x 16 where there is no estimate
  if (pad > 0) {
    cv::Mat lp, rp;
    cv::copyMakeBorder(left, lp, 0, 0, pad, 0, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(right, rp, 0, 0, pad, 0, cv::BORDER_REPLICATE);
    cv::Mat padded;
    sgbm->compute(lp, rp, padded);
    fixed = padded(cv::Rect(pad, 0, left.cols, left.rows));
  } else {
    sgbm->compute(left, right, fixed);
  }

  // Texture: the mean absolute x-gradient of the (grey) left image over the matching block.
  cv::Mat texture;
  if (o.min_texture > 0.0) {
    cv::Mat grey = left;
    if (left.channels() == 3) cv::cvtColor(left, grey, cv::COLOR_BGR2GRAY);
    cv::Mat gx;
    cv::Sobel(grey, gx, CV_32F, 1, 0, 3, 0.25);  // 3x3 Sobel / 4: a step of 1 grey level gives 1
    gx = cv::abs(gx);
    cv::blur(gx, texture, cv::Size(o.block_size, o.block_size), cv::Point(-1, -1), cv::BORDER_REPLICATE);
  }

  Disparity out;
  out.disparity.create(left.size(), CV_32F);
  out.valid.create(left.size(), CV_8U);
  const auto invalid = static_cast<std::int16_t>((o.min_disparity_px - 1) * 16);
  for (int y = 0; y < left.rows; ++y) {
    const auto* in = fixed.ptr<std::int16_t>(y);
    auto* d = out.disparity.ptr<float>(y);
    auto* v = out.valid.ptr<std::uint8_t>(y);
    const float* t = texture.empty() ? nullptr : texture.ptr<float>(y);
    const auto min_texture = static_cast<float>(o.min_texture);
    for (int x = 0; x < left.cols; ++x) {
      if (in[x] <= invalid || (t != nullptr && t[x] < min_texture)) {
        d[x] = kNaN;
        v[x] = 0;
        continue;
      }
      const float value = static_cast<float>(in[x]) / 16.0F;
      d[x] = o.subpixel ? value : std::round(value);
      v[x] = 255;
    }
  }
  if (o.fill_holes) fill_rows(out.disparity);
  return out;
}

cv::Mat occlusion_from_gt(const cv::Mat& gt) {
  if (gt.type() != CV_32F) throw InputError("a ground-truth disparity must be a float image (CV_32F)");
  cv::Mat occluded(gt.size(), CV_8U, cv::Scalar(0));
  constexpr float kTolerancePx = 0.5F;
  for (int y = 0; y < gt.rows; ++y) {
    const auto* g = gt.ptr<float>(y);
    auto* occ = occluded.ptr<std::uint8_t>(y);
    // A pixel is occluded when a pixel to its right lands on it (within half a pixel) or left of
    // it in the right image: that breaks the left-to-right order, which only a nearer surface
    // does (x2 > x and x2 - d2 < x - d + 0.5 give d2 > d + 0.5).
    float min_right_x = std::numeric_limits<float>::infinity();
    for (int x = gt.cols - 1; x >= 0; --x) {
      const float d = g[x];
      if (!(d > 0.0F)) continue;
      const float xr = static_cast<float>(x) - d;
      if (xr < -kTolerancePx || min_right_x < xr + kTolerancePx) occ[x] = 255;
      min_right_x = std::min(min_right_x, xr);
    }
  }
  return occluded;
}

DisparityScore score_disparity(const cv::Mat& disparity, const cv::Mat& gt, double threshold_px) {
  if (disparity.type() != CV_32F || gt.type() != CV_32F) {
    throw InputError("disparity scoring needs two float images (CV_32F)");
  }
  if (disparity.size() != gt.size()) {
    throw InputError(fmt::format("the disparity is {}x{} but the ground truth {}x{}", disparity.cols, disparity.rows,
                                 gt.cols, gt.rows));
  }
  const cv::Mat occluded = occlusion_from_gt(gt);
  DisparityScore s;
  std::size_t bad = 0;
  std::size_t bad_nonocc = 0;
  std::size_t estimated = 0;
  for (int y = 0; y < gt.rows; ++y) {
    const auto* g = gt.ptr<float>(y);
    const auto* d = disparity.ptr<float>(y);
    const auto* occ = occluded.ptr<std::uint8_t>(y);
    for (int x = 0; x < gt.cols; ++x) {
      if (!(g[x] > 0.0F)) continue;
      ++s.gt_pixels;
      const bool has = !std::isnan(d[x]);
      if (has) ++estimated;
      const bool is_bad = !has || std::abs(static_cast<double>(d[x]) - g[x]) > threshold_px;
      if (is_bad) ++bad;
      if (occ[x] == 0) {
        ++s.nonocc_pixels;
        if (is_bad) ++bad_nonocc;
      }
    }
  }
  if (s.gt_pixels == 0) throw InputError("the ground truth has no known pixel (all <= 0)");
  s.bad_all = static_cast<double>(bad) / static_cast<double>(s.gt_pixels);
  s.coverage = static_cast<double>(estimated) / static_cast<double>(s.gt_pixels);
  s.bad_nonocc = s.nonocc_pixels > 0 ? static_cast<double>(bad_nonocc) / static_cast<double>(s.nonocc_pixels) : 0.0;
  return s;
}

namespace {

cv::Mat decode_file(const std::string& path, int flags, std::string_view what) {
  constexpr std::uintmax_t kMaxImageBytes = std::uintmax_t{1} << 30;
  const std::string bytes = read_input_file(path, what, kMaxImageBytes);
  const std::vector<std::uint8_t> buffer(bytes.begin(), bytes.end());
  cv::Mat image = cv::imdecode(buffer, flags);
  if (image.empty()) {
    throw InputError(fmt::format("{}: not an image OpenCV can read ({} bytes)", path, bytes.size()), std::nullopt,
                     "give a PNG, PGM/PPM, TIFF, JPEG or PFM file");
  }
  return image;
}

}  // namespace

cv::Mat read_stereo_image(const std::string& path, bool colour) {
  cv::Mat image = decode_file(path, colour ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE, "stereo image");
  if (image.depth() != CV_8U) {
    throw InputError(fmt::format("{}: stereo images must have 8 bits per channel", path));
  }
  return image;
}

cv::Mat read_disparity(const std::string& path, double scale) {
  if (!(scale > 0.0) || !std::isfinite(scale)) {
    throw InputError(fmt::format("the disparity scale must be > 0 (got {})", scale));
  }
  const cv::Mat raw = decode_file(path, cv::IMREAD_UNCHANGED, "disparity file");
  if (raw.channels() != 1) {
    throw InputError(fmt::format("{}: a disparity file has one channel (this one has {})", path, raw.channels()),
                     std::nullopt, "give the ground-truth disparity image, not a colour view of it");
  }
  cv::Mat d;
  raw.convertTo(d, CV_32F, 1.0 / scale);
  cv::patchNaNs(d, 0.0);  // NaN (PFM) = unknown
  return d;
}

// Disparity colour-mapped (turbo, 0 .. the 99th percentile of the matched disparities, at most
/// `max_disparity`), black where there is no estimate.
cv::Mat disparity_view(const cv::Mat& disparity, const cv::Mat& valid, double max_disparity) {
  std::vector<float> matched;
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      if (valid.at<std::uint8_t>(y, x) != 0) matched.push_back(disparity.at<float>(y, x));
    }
  }
  if (!matched.empty()) {
    const auto q = matched.begin() + static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(matched.size() - 1));
    std::nth_element(matched.begin(), q, matched.end());
    max_disparity = std::clamp(static_cast<double>(*q), 1.0, max_disparity);
  }
  cv::Mat scaled(disparity.size(), CV_8U);
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      const float d = disparity.at<float>(y, x);
      scaled.at<std::uint8_t>(y, x) =
          std::isnan(d) ? 0 : cv::saturate_cast<std::uint8_t>(255.0 * std::clamp(d / max_disparity, 0.0, 1.0));
    }
  }
  cv::Mat view;
  cv::applyColorMap(scaled, view, cv::COLORMAP_TURBO);
  for (int y = 0; y < view.rows; ++y) {
    for (int x = 0; x < view.cols; ++x) {
      if (std::isnan(disparity.at<float>(y, x))) {
        view.at<cv::Vec3b>(y, x) = cv::Vec3b(0, 0, 0);
      } else if (valid.at<std::uint8_t>(y, x) == 0) {
        view.at<cv::Vec3b>(y, x) /= 2;  // filled: darker
      }
    }
  }
  return view;
}

void write_disparity(const std::string& path, const cv::Mat& disparity) {
  if (disparity.type() != CV_32F) throw InputError("a disparity to write must be a float image (CV_32F)");
  const std::filesystem::path p(path);
  const std::string ext = p.extension().string();
  std::vector<std::uint8_t> bytes;
  if (ext == ".pfm") {
    if (!cv::imencode(".pfm", disparity, bytes)) throw RuntimeError(fmt::format("{}: PFM encoding failed", path));
  } else if (ext == ".png") {
    cv::Mat fixed(disparity.size(), CV_16U);
    for (int y = 0; y < disparity.rows; ++y) {
      const auto* d = disparity.ptr<float>(y);
      auto* f = fixed.ptr<std::uint16_t>(y);
      for (int x = 0; x < disparity.cols; ++x) {
        const float v = d[x];
        f[x] = std::isnan(v) || v <= 0.0F ? 0 : static_cast<std::uint16_t>(std::min(65535.0F, std::round(256.0F * v)));
      }
    }
    if (!cv::imencode(".png", fixed, bytes)) throw RuntimeError(fmt::format("{}: PNG encoding failed", path));
  } else {
    throw InputError(fmt::format("{}: a disparity is written as .pfm or .png (got '{}')", path, ext));
  }
  write_output_file(p, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), "disparity file");
}

}  // namespace vtb::perception
