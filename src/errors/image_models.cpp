#include "vtb/errors/image_models.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "vtb/core/error.hpp"
#include "vtb/sensors/image_mat.hpp"
#include "vtb/sensors/sim/camera.hpp"

namespace vtb::errors {

// ---- the base ----

std::optional<Image> ImageErrorModel::process(const Sample<Image>& in) {
  const Image& image = in.value();
  if (image.encoding != "mono8" && image.encoding != "rgb8") {
    throw InputError(fmt::format("{} ({}): images must be mono8 or rgb8 (got '{}' on input 'in')", name(), type(),
                                 image.encoding),
                     std::nullopt, "connect a camera's image output, not a depth or id image");
  }
  cv::Mat pixels = image_view(image).clone();
  Image out = image;
  if (!apply(pixels, out, in.stamp)) return std::nullopt;
  return with_pixels(out, pixels);
}

cv::Mat ImageErrorModel::to_linear(const cv::Mat& bytes) const {
  const double gamma = gamma_ != nullptr ? gamma_->value() : 1.0;
  cv::Mat lut(1, 256, CV_32F);
  for (int b = 0; b < 256; ++b) lut.at<float>(b) = static_cast<float>(std::pow(b / 255.0, gamma));
  cv::Mat linear(bytes.size(), CV_MAKETYPE(CV_32F, bytes.channels()));
  const int n = bytes.cols * bytes.channels();
  for (int y = 0; y < bytes.rows; ++y) {
    const auto* b = bytes.ptr<std::uint8_t>(y);
    auto* l = linear.ptr<float>(y);
    for (int x = 0; x < n; ++x) l[x] = lut.at<float>(b[x]);
  }
  return linear;
}

cv::Mat ImageErrorModel::to_bytes(const cv::Mat& linear) const {
  const double inv_gamma = 1.0 / (gamma_ != nullptr ? gamma_->value() : 1.0);
  cv::Mat bytes(linear.size(), CV_MAKETYPE(CV_8U, linear.channels()));
  const int n = linear.cols * linear.channels();
  for (int y = 0; y < linear.rows; ++y) {
    const auto* l = linear.ptr<float>(y);
    auto* b = bytes.ptr<std::uint8_t>(y);
    for (int x = 0; x < n; ++x) {
      const double v = std::clamp(static_cast<double>(l[x]), 0.0, 1.0);
      b[x] = static_cast<std::uint8_t>(std::lround(255.0 * std::pow(v, inv_gamma)));
    }
  }
  return bytes;
}

// ---- noise ----

ImageNoise::ImageNoise(const ComponentContext& ctx) : ImageErrorModel(ctx) { declare_gamma(); }

void ImageNoise::start(TimeNs) { noise_rng_ = rng().fork("pixels"); }

bool ImageNoise::apply(cv::Mat& pixels, Image&, TimeNs) {
  cv::Mat l = to_linear(pixels);
  const double full = full_well_.value();
  const double read = read_sigma_.value();
  const bool shot = shot_.value();
  const int n = l.cols * l.channels();
  for (int y = 0; y < l.rows; ++y) {
    auto* p = l.ptr<float>(y);
    for (int x = 0; x < n; ++x) {
      double e = static_cast<double>(p[x]) * full;
      if (shot) {
        // Poisson: exact for few electrons, its normal limit for many.
        e = e < 20.0 ? static_cast<double>(noise_rng_.poisson(e)) : e + std::sqrt(e) * noise_rng_.normal();
      }
      if (read > 0.0) e += read * noise_rng_.normal();
      p[x] = static_cast<float>(e / full);
    }
  }
  pixels = to_bytes(l);
  return true;
}

// ---- exposure ----

Exposure::Exposure(const ComponentContext& ctx) : ImageErrorModel(ctx) { declare_gamma(); }

bool Exposure::apply(cv::Mat& pixels, Image&, TimeNs) {
  cv::Mat l = to_linear(pixels);
  l = l * gain_.value() + black_.value();
  pixels = to_bytes(l);
  return true;
}

// ---- vignetting ----

Vignetting::Vignetting(const ComponentContext& ctx) : ImageErrorModel(ctx) { declare_gamma(); }

bool Vignetting::apply(cv::Mat& pixels, Image& image, TimeNs) {
  if (gain_.size() != pixels.size()) {
    gain_.create(pixels.size(), CV_32F);
    const double cx = image.cx_px > 0.0 ? image.cx_px : 0.5 * (pixels.cols - 1);
    const double cy = image.cy_px > 0.0 ? image.cy_px : 0.5 * (pixels.rows - 1);
    // The farthest corner from the principal point loses `corner_falloff`.
    double r2_corner = 0.0;
    for (const double u : {0.0, pixels.cols - 1.0}) {
      for (const double v : {0.0, pixels.rows - 1.0}) r2_corner = std::max(r2_corner, (u - cx) * (u - cx) + (v - cy) * (v - cy));
    }
    for (int v = 0; v < pixels.rows; ++v) {
      for (int u = 0; u < pixels.cols; ++u) {
        const double r2 = (u - cx) * (u - cx) + (v - cy) * (v - cy);
        gain_.at<float>(v, u) = static_cast<float>(1.0 - strength_.value() * r2 / std::max(r2_corner, 1.0));
      }
    }
  }
  cv::Mat l = to_linear(pixels);
  cv::Mat g = gain_;
  if (l.channels() == 3) cv::merge(std::vector<cv::Mat>{gain_, gain_, gain_}, g);
  pixels = to_bytes(l.mul(g));
  return true;
}

// ---- blur ----

Blur::Blur(const ComponentContext& ctx) : ImageErrorModel(ctx) { declare_gamma(); }

bool Blur::apply(cv::Mat& pixels, Image&, TimeNs) {
  cv::Mat l = to_linear(pixels);  // light is blurred, not display bytes
  if (defocus_.value() > 0.0) {
    const double r = defocus_.value();
    const int k = 2 * static_cast<int>(std::ceil(r)) + 1;
    cv::Mat disc(k, k, CV_32F, cv::Scalar(0.0F));
    const double c = 0.5 * (k - 1);
    // Anti-aliased disc: the covered fraction of each kernel cell, by 4 x 4 sub-samples.
    for (int y = 0; y < k; ++y) {
      for (int x = 0; x < k; ++x) {
        int inside = 0;
        for (int sy = 0; sy < 4; ++sy) {
          for (int sx = 0; sx < 4; ++sx) {
            const double dx = x - c + (sx + 0.5) / 4.0 - 0.5;
            const double dy = y - c + (sy + 0.5) / 4.0 - 0.5;
            inside += dx * dx + dy * dy <= r * r;
          }
        }
        disc.at<float>(y, x) = static_cast<float>(inside);
      }
    }
    disc /= cv::sum(disc)[0];
    cv::filter2D(l, l, -1, disc, cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT);
  }
  if (motion_.value() > 0.0) {
    const double len = motion_.value();
    const int k = 2 * static_cast<int>(std::ceil(0.5 * len)) + 1;
    cv::Mat line(k, k, CV_32F, cv::Scalar(0.0F));
    const double c = 0.5 * (k - 1);
    const double ca = std::cos(motion_angle_.value());
    const double sa = std::sin(motion_angle_.value());
    const int steps = 8 * k;
    for (int i = 0; i <= steps; ++i) {
      const double t = (static_cast<double>(i) / steps - 0.5) * len;
      const int x = static_cast<int>(std::lround(c + t * ca));
      const int y = static_cast<int>(std::lround(c + t * sa));
      line.at<float>(y, x) += 1.0F;
    }
    line /= cv::sum(line)[0];
    cv::filter2D(l, l, -1, line, cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT);
  }
  pixels = to_bytes(l);
  return true;
}

// ---- lens distortion ----

LensDistortion::LensDistortion(const ComponentContext& ctx) : ImageErrorModel(ctx) {}

bool LensDistortion::apply(cv::Mat& pixels, Image& image, TimeNs) {
  if (!image.distortion.empty()) {
    throw InputError(fmt::format("{} ({}): the image is distorted already (its distortion coefficients are set)",
                                 name(), type()),
                     std::nullopt, "apply error.lens_distortion to an ideal camera's images");
  }
  if (!(image.fx_px > 0.0) || !(image.fy_px > 0.0)) {
    throw InputError(fmt::format("{} ({}): the image has no intrinsics (fx_px, fy_px)", name(), type()));
  }
  sim::CameraIntrinsics c;
  c.width = static_cast<std::uint32_t>(pixels.cols);
  c.height = static_cast<std::uint32_t>(pixels.rows);
  c.fx_px = image.fx_px;
  c.fy_px = image.fy_px;
  c.cx_px = image.cx_px;
  c.cy_px = image.cy_px;
  c.distortion = {k1_.value(), k2_.value(), p1_.value(), p2_.value(), k3_.value()};
  const std::array<double, 4> key{c.fx_px, c.fy_px, c.cx_px, c.cy_px};
  if (map_x_.size() != pixels.size() || key != map_for_) {
    if (!c.one_to_one()) {
      throw InputError(fmt::format("{} ({}): the distortion (k1 {}, k2 {}, p1 {}, p2 {}, k3 {}) folds this {}x{} "
                                   "image over at its corners",
                                   name(), type(), k1_.value(), k2_.value(), p1_.value(), p2_.value(), k3_.value(),
                                   pixels.cols, pixels.rows),
                       std::nullopt, "use smaller distortion coefficients");
    }
    // Each pixel of the distorted image shows what the ideal image has at its undistorted place.
    map_x_.create(pixels.size(), CV_32F);
    map_y_.create(pixels.size(), CV_32F);
    for (int v = 0; v < pixels.rows; ++v) {
      for (int u = 0; u < pixels.cols; ++u) {
        const auto ideal = c.undistort((u - c.cx_px) / c.fx_px, (v - c.cy_px) / c.fy_px);
        map_x_.at<float>(v, u) = static_cast<float>(c.cx_px + c.fx_px * ideal[0]);
        map_y_.at<float>(v, u) = static_cast<float>(c.cy_px + c.fy_px * ideal[1]);
      }
    }
    map_for_ = key;
  }
  cv::Mat out;
  cv::remap(pixels, out, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  pixels = out;
  image.distortion.assign(c.distortion.begin(), c.distortion.end());
  return true;
}

// ---- lens dirt ----

LensDirt::LensDirt(const ComponentContext& ctx) : ImageErrorModel(ctx) { declare_gamma(); }

void LensDirt::start(TimeNs) {
  RandomStream dirt = rng().fork("dirt");
  blotches_.clear();
  for (std::int64_t k = 0; k < count_.value(); ++k) {
    Blotch b;
    b.u = dirt.uniform();
    b.v = dirt.uniform();
    b.radius = radius_.value() * dirt.uniform(0.5, 1.5);
    b.opacity = opacity_.value() * dirt.uniform(0.5, 1.0);
    blotches_.push_back(b);
  }
  transmission_.release();
}

bool LensDirt::apply(cv::Mat& pixels, Image&, TimeNs) {
  if (transmission_.size() != pixels.size()) {
    transmission_.create(pixels.size(), CV_32F);
    transmission_.setTo(1.0F);
    const double w = pixels.cols;
    for (const Blotch& b : blotches_) {
      const double r = std::max(b.radius * w, 0.5);
      const double cu = b.u * pixels.cols;
      const double cv_ = b.v * pixels.rows;
      const int u0 = std::max(0, static_cast<int>(cu - 3 * r)), u1 = std::min(pixels.cols - 1, static_cast<int>(cu + 3 * r));
      const int v0 = std::max(0, static_cast<int>(cv_ - 3 * r)), v1 = std::min(pixels.rows - 1, static_cast<int>(cv_ + 3 * r));
      for (int v = v0; v <= v1; ++v) {
        for (int u = u0; u <= u1; ++u) {
          const double d2 = ((u - cu) * (u - cu) + (v - cv_) * (v - cv_)) / (r * r);
          transmission_.at<float>(v, u) *= static_cast<float>(1.0 - b.opacity * std::exp(-0.5 * d2 * 4.0));
        }
      }
    }
  }
  cv::Mat l = to_linear(pixels);
  cv::Mat t = transmission_;
  if (l.channels() == 3) cv::merge(std::vector<cv::Mat>{transmission_, transmission_, transmission_}, t);
  pixels = to_bytes(l.mul(t));
  return true;
}

// ---- pixel defects ----

PixelDefects::PixelDefects(const ComponentContext& ctx) : ImageErrorModel(ctx) {}

void PixelDefects::start(TimeNs) {
  defect_rng_ = rng().fork("defects");
  defects_.release();
}

bool PixelDefects::apply(cv::Mat& pixels, Image&, TimeNs) {
  if (defects_.empty()) {
    // Drawn once, for the sensor's size: the same pixels are broken in every image.
    defects_.create(pixels.size(), CV_8U);
    for (int v = 0; v < pixels.rows; ++v) {
      for (int u = 0; u < pixels.cols; ++u) {
        const double x = defect_rng_.uniform();
        const std::uint8_t d = x < dead_.value() ? 1 : (x < dead_.value() + hot_.value() ? 2 : 0);
        defects_.at<std::uint8_t>(v, u) = d;
        dead_count_ += d == 1;
        hot_count_ += d == 2;
      }
    }
  }
  if (defects_.size() != pixels.size()) {
    throw InputError(fmt::format("{} ({}): the images changed size from {}x{} to {}x{}", name(), type(), defects_.cols,
                                 defects_.rows, pixels.cols, pixels.rows));
  }
  pixels.setTo(cv::Scalar::all(0), defects_ == 1);
  pixels.setTo(cv::Scalar::all(255), defects_ == 2);
  return true;
}

nlohmann::json PixelDefects::report() const { return {{"dead_pixels", dead_count_}, {"hot_pixels", hot_count_}}; }

// ---- JPEG ----

Jpeg::Jpeg(const ComponentContext& ctx) : ImageErrorModel(ctx) {}

bool Jpeg::apply(cv::Mat& pixels, Image&, TimeNs) {
  const bool colour = pixels.channels() == 3;
  cv::Mat bgr = pixels;
  if (colour) cv::cvtColor(pixels, bgr, cv::COLOR_RGB2BGR);  // OpenCV's JPEG codec takes BGR
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, static_cast<int>(quality_.value())})) {
    throw RuntimeError(fmt::format("{}: OpenCV could not encode a {}x{} image as JPEG", name(), pixels.cols, pixels.rows));
  }
  pixels = cv::imdecode(bytes, colour ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
  if (colour) cv::cvtColor(pixels, pixels, cv::COLOR_BGR2RGB);
  return true;
}

}  // namespace vtb::errors
