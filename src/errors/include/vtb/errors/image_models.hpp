#pragma once
// Error models for camera images (vtb.Image, mono8 or rgb8): each an ErrorModel<Image> (switched
// off, it forwards its input bit-identically). Photometric models work on linear intensities:
// a display byte b is l = (b / 255)^gamma (the camera's gamma, 2.2 by default, as sim.camera's),
// the result is encoded back with round(255 clamp(l, 0, 1)^(1 / gamma)). Timing errors
// (latency, drops, left/right desynchronization) are error.timing.image.
//
//   error.image_noise      shot noise (variance proportional to the signal) and read noise
//   error.exposure         gain (exposure time x analog gain) and black level, with clipping
//   error.vignetting       radial fall-off of the illumination towards the corners
//   error.blur             defocus (disc) and linear motion blur
//   error.lens_distortion  the ideal image warped by radial-tangential distortion (the image then
//                          carries the coefficients, so rectification has something to undo)
//   error.lens_dirt        dust and dirt blotches on the lens: soft, darker, persistent discs
//   error.pixel_defects    dead (black) and hot (white) pixels at fixed places
//   error.jpeg             JPEG compression artefacts (encoded and decoded at a quality)

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "vtb/errors/error_model.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::errors {

/// The base of the image models: checks the encoding (mono8 or rgb8, InputError naming the
/// component otherwise) and gives the pixels as a cv::Mat copy to change.
class ImageErrorModel : public ErrorModel<Image> {
 public:
  std::optional<Image> process(const Sample<Image>& in) final;

 protected:
  explicit ImageErrorModel(const ComponentContext& ctx) : ErrorModel(ctx) {}
  /// Changes `pixels` (CV_8UC1 or CV_8UC3, a copy of the input's); may change `image`'s metadata
  /// (distortion). Returns false when the image is lost.
  virtual bool apply(cv::Mat& pixels, Image& image, TimeNs stamp) = 0;
  /// Display byte <-> linear intensity with the camera's gamma (`gamma` parameter).
  [[nodiscard]] cv::Mat to_linear(const cv::Mat& bytes) const;
  [[nodiscard]] cv::Mat to_bytes(const cv::Mat& linear) const;
  void declare_gamma() {
    gamma_ = &param<double>("gamma", 2.2).range(0.1, 10.0).doc("the camera's display gamma (1: linear bytes)");
  }

 private:
  Param<double>* gamma_ = nullptr;
};

class ImageNoise final : public ImageErrorModel {
 public:
  explicit ImageNoise(const ComponentContext& ctx);
  void start(TimeNs now) override;

 private:
  bool apply(cv::Mat& pixels, Image& image, TimeNs stamp) override;
  Param<double>& full_well_ = param<double>("full_well_electrons", 10000.0).range(1.0, 1e9)
                                  .doc("photo-electrons at full scale; the shot noise of N electrons has σ = sqrt(N)");
  Param<bool>& shot_ = param<bool>("shot_noise", true).doc("Poisson shot noise of the photo-electrons");
  Param<double>& read_sigma_ = param<double>("read_sigma_electrons", 10.0).range(0.0, 1e6)
                                   .doc("σ of the read noise, electrons");
  RandomStream noise_rng_;
};

class Exposure final : public ImageErrorModel {
 public:
  explicit Exposure(const ComponentContext& ctx);

 private:
  bool apply(cv::Mat& pixels, Image& image, TimeNs stamp) override;
  Param<double>& gain_ = param<double>("gain", 1.0).range(0.0, 1e3)
                             .doc("factor on the linear intensity (exposure time x gain; > 1 saturates, < 1 darkens)");
  Param<double>& black_ = param<double>("black_level", 0.0).range(0.0, 1.0)
                              .doc("added linear intensity (sensor offset), before clipping to [0, 1]");
};

class Vignetting final : public ImageErrorModel {
 public:
  explicit Vignetting(const ComponentContext& ctx);

 private:
  bool apply(cv::Mat& pixels, Image& image, TimeNs stamp) override;
  Param<double>& strength_ = param<double>("corner_falloff", 0.3).range(0.0, 1.0)
                                 .doc("fraction of the light lost at the image corners; the loss grows with the "
                                      "squared distance from the principal point");
  cv::Mat gain_;  ///< per pixel, for the size last seen
};

class Blur final : public ImageErrorModel {
 public:
  explicit Blur(const ComponentContext& ctx);

 private:
  bool apply(cv::Mat& pixels, Image& image, TimeNs stamp) override;
  Param<double>& defocus_ = param<double>("defocus_radius_px", 0.0).unit("px").range(0.0, 100.0)
                                .doc("radius of the defocus disc (0: sharp)");
  Param<double>& motion_ = param<double>("motion_length_px", 0.0).unit("px").range(0.0, 200.0)
                               .doc("length of a linear motion blur (0: none)");
  Param<double>& motion_angle_ = param<double>("motion_angle_rad", 0.0).unit("rad").range(-6.3, 6.3)
                                     .doc("direction of the motion blur in the image (0: along the rows)");
};

class LensDistortion final : public ImageErrorModel {
 public:
  explicit LensDistortion(const ComponentContext& ctx);

 private:
  bool apply(cv::Mat& pixels, Image& image, TimeNs stamp) override;
  Param<double>& k1_ = param<double>("k1", -0.1).range(-10.0, 10.0).doc("radial distortion k1");
  Param<double>& k2_ = param<double>("k2", 0.0).range(-10.0, 10.0).doc("radial distortion k2");
  Param<double>& p1_ = param<double>("p1", 0.0).range(-1.0, 1.0).doc("tangential distortion p1");
  Param<double>& p2_ = param<double>("p2", 0.0).range(-1.0, 1.0).doc("tangential distortion p2");
  Param<double>& k3_ = param<double>("k3", 0.0).range(-10.0, 10.0).doc("radial distortion k3");
  cv::Mat map_x_, map_y_;  ///< for the size and intrinsics last seen
  std::array<double, 4> map_for_{};
};

class LensDirt final : public ImageErrorModel {
 public:
  explicit LensDirt(const ComponentContext& ctx);
  void start(TimeNs now) override;

 private:
  bool apply(cv::Mat& pixels, Image& image, TimeNs stamp) override;
  Param<std::int64_t>& count_ = param("blotch_count", 5).range(0, 10000).doc("dirt blotches on the lens");
  Param<double>& radius_ = param<double>("blotch_radius", 0.03).range(0.0, 1.0)
                               .doc("mean blotch radius as a fraction of the image width (0.5 to 1.5 times it)");
  Param<double>& opacity_ = param<double>("opacity", 0.5).range(0.0, 1.0)
                                .doc("light a blotch's centre loses (soft edges, Gaussian profile)");
  struct Blotch {
    double u = 0.0, v = 0.0;  ///< centre, fractions of width and height
    double radius = 0.0;      ///< fraction of the width
    double opacity = 0.0;
  };
  std::vector<Blotch> blotches_;
  cv::Mat transmission_;  ///< per pixel, for the size last seen
};

class PixelDefects final : public ImageErrorModel {
 public:
  explicit PixelDefects(const ComponentContext& ctx);
  void start(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

 private:
  bool apply(cv::Mat& pixels, Image& image, TimeNs stamp) override;
  Param<double>& dead_ = param<double>("dead_fraction", 1e-4).range(0.0, 1.0).doc("fraction of pixels stuck black");
  Param<double>& hot_ = param<double>("hot_fraction", 1e-4).range(0.0, 1.0).doc("fraction of pixels stuck white");
  RandomStream defect_rng_;
  cv::Mat defects_;  ///< CV_8U per pixel: 0 fine, 1 dead, 2 hot; drawn for the first size seen
  std::uint64_t dead_count_ = 0, hot_count_ = 0;
};

class Jpeg final : public ImageErrorModel {
 public:
  explicit Jpeg(const ComponentContext& ctx);

 private:
  bool apply(cv::Mat& pixels, Image& image, TimeNs stamp) override;
  Param<std::int64_t>& quality_ = param("quality", 75).range(1, 100).doc("JPEG quality (100: best)");
};

}  // namespace vtb::errors
