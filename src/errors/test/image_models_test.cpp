// Image error models, driven through process() with fixed seeds, and on a board (bypass).
// Statistical tolerances are multiples of the standard error.

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "test_support.hpp"
#include "vtb/core/error.hpp"
#include "vtb/errors/image_models.hpp"
#include "vtb/sensors/image_mat.hpp"
#include "vtb/sensors/sim/camera.hpp"

namespace vtb::errors {
namespace {

using test::make;
using test::sample;

constexpr double kF = 200.0;

/// A mono8 image of constant grey `level` (or rgb8 of three levels), with intrinsics.
Image flat(int width, int height, std::uint8_t level, bool rgb = false) {
  const cv::Mat m(height, width, rgb ? CV_8UC3 : CV_8UC1, cv::Scalar(level, level, level));
  return to_image(m, kF, kF, 0.5 * (width - 1), 0.5 * (height - 1));
}

/// A mono8 checkerboard of `square`-px squares, 40 and 200.
Image checkerboard(int width, int height, int square = 6) {
  cv::Mat m(height, width, CV_8UC1);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) m.at<std::uint8_t>(v, u) = ((u / square + v / square) % 2) != 0 ? 200 : 40;
  }
  return to_image(m, kF, kF, 0.5 * (width - 1), 0.5 * (height - 1));
}

cv::Mat pixels(const Image& image) { return image_view(image); }

/// Mean squared horizontal gradient (blur lowers it; the sum of |gradient| it would keep).
double gradient_energy(const Image& image) {
  cv::Mat gx;
  cv::Sobel(pixels(image), gx, CV_32F, 1, 0);
  return cv::mean(gx.mul(gx))[0];
}

TEST(ImageNoise, ShotAndReadNoiseHaveTheirVariance) {
  // gamma 1: linear bytes. Level 128 of a 10 000-electron well: 5020 electrons, shot σ 70.9 e,
  // read σ 30 e: σ = 77.0 e = 1.96 grey levels.
  auto m = make<ImageNoise>({{"gamma", 1.0}, {"full_well_electrons", 10000.0}, {"read_sigma_electrons", 30.0}});
  const auto out = m->process(sample<Image>(0, flat(200, 100, 128)));
  ASSERT_TRUE(out);
  cv::Scalar mean, sd;
  cv::meanStdDev(pixels(*out), mean, sd);
  const double e = 128.0 / 255.0 * 10000.0;
  const double sigma = std::sqrt(e + 30.0 * 30.0) / 10000.0 * 255.0;
  // Rounding to bytes adds 1/12 grey level^2. 20 000 pixels: SE of σ ~ σ / sqrt(2n) = 0.5 %.
  EXPECT_NEAR(sd[0], std::sqrt(sigma * sigma + 1.0 / 12.0), 0.03 * sigma);
  EXPECT_NEAR(mean[0], 128.0, 0.05);
  // Dark pixels: the read noise alone, as the shot noise vanishes.
  auto r = make<ImageNoise>({{"gamma", 1.0}, {"shot_noise", false}, {"read_sigma_electrons", 100.0}});
  cv::meanStdDev(pixels(*r->process(sample<Image>(0, flat(200, 100, 100)))), mean, sd);
  EXPECT_NEAR(sd[0], std::sqrt(std::pow(100.0 / 10000.0 * 255.0, 2) + 1.0 / 12.0), 0.03 * 2.55);
  // Same seed, same noise; another seed, other noise.
  auto again = make<ImageNoise>({{"gamma", 1.0}, {"full_well_electrons", 10000.0}, {"read_sigma_electrons", 30.0}});
  EXPECT_EQ(again->process(sample<Image>(0, flat(200, 100, 128)))->data, out->data);
  auto other = make<ImageNoise>({{"gamma", 1.0}, {"full_well_electrons", 10000.0}, {"read_sigma_electrons", 30.0}}, 43);
  EXPECT_NE(other->process(sample<Image>(0, flat(200, 100, 128)))->data, out->data);
}

TEST(Exposure, GainInLinearLightWithClipping) {
  auto m = make<Exposure>({{"gain", 2.0}});
  const auto out = m->process(sample<Image>(0, flat(10, 10, 100)));
  // gamma 2.2: 100 -> linear 0.1278 -> x2 -> 0.2556 -> byte round(255 * 0.2556^(1/2.2)) = 137.
  EXPECT_EQ(pixels(*out).at<std::uint8_t>(5, 5), 137);
  const auto clipped = make<Exposure>({{"gain", 10.0}})->process(sample<Image>(0, flat(10, 10, 200)));
  EXPECT_EQ(pixels(*clipped).at<std::uint8_t>(5, 5), 255);
  const auto black = make<Exposure>({{"gain", 0.0}, {"black_level", 0.0}})->process(sample<Image>(0, flat(10, 10, 200)));
  EXPECT_EQ(pixels(*black).at<std::uint8_t>(5, 5), 0);
}

TEST(Vignetting, TheCornersLoseTheirShare) {
  auto m = make<Vignetting>({{"corner_falloff", 0.4}, {"gamma", 1.0}});
  const auto out = m->process(sample<Image>(0, flat(101, 61, 200, true)));
  const cv::Mat p = pixels(*out);
  EXPECT_EQ(p.at<cv::Vec3b>(30, 50)[0], 200);                 // the centre keeps its light
  EXPECT_EQ(p.at<cv::Vec3b>(0, 0)[1], 120);                   // a corner 60 % of it
  EXPECT_NEAR(p.at<cv::Vec3b>(30, 0)[2], 200.0 * (1.0 - 0.4 * 2500.0 / 3400.0), 0.6);  // the middle of an edge
}

TEST(Blur, DefocusAndMotionSoftenEdgesAndKeepTheLight) {
  const Image board = checkerboard(128, 96, 16);
  const double sharp = gradient_energy(board);
  const auto defocus = make<Blur>({{"defocus_radius_px", 2.0}})->process(sample<Image>(0, board));
  const auto motion = make<Blur>({{"motion_length_px", 7.0}})->process(sample<Image>(0, board));
  const auto vertical = make<Blur>({{"motion_length_px", 7.0}, {"motion_angle_rad", 1.5707963267948966}})
                            ->process(sample<Image>(0, board));
  EXPECT_LT(gradient_energy(*defocus), 0.6 * sharp);
  EXPECT_LT(gradient_energy(*motion), 0.6 * sharp);         // along the rows: x-gradients smeared
  EXPECT_GT(gradient_energy(*vertical), 0.75 * sharp);      // along the columns: x-gradients kept but near corners
  // The mean light stays (blur redistributes it): linear mean within 1 %.
  auto linear_mean = [](const Image& im) {
    cv::Mat f;
    pixels(im).convertTo(f, CV_32F, 1.0 / 255.0);
    cv::pow(f, 2.2, f);
    return cv::mean(f)[0];
  };
  EXPECT_NEAR(linear_mean(*defocus), linear_mean(board), 0.01 * linear_mean(board));
}

TEST(LensDistortion, MovesPixelsAsTheModelSaysAndTagsTheImage) {
  // A single bright pixel at an ideal position appears where the distortion maps it.
  cv::Mat m(121, 161, CV_8UC1, cv::Scalar(0));
  const int u0 = 140, v0 = 100;
  m.at<std::uint8_t>(v0, u0) = 255;
  const Image ideal = to_image(m, kF, kF, 80.0, 60.0);
  auto model = make<LensDistortion>({{"k1", -0.3}, {"k2", 0.05}});
  const auto out = model->process(sample<Image>(0, ideal));
  ASSERT_EQ(out->distortion.size(), 5U);
  EXPECT_DOUBLE_EQ(out->distortion[0], -0.3);
  sim::CameraIntrinsics c = sim::CameraIntrinsics::centred(161, 121, kF);
  c.distortion = {-0.3, 0.05, 0.0, 0.0, 0.0};
  const auto d = c.distort((u0 - 80.0) / kF, (v0 - 60.0) / kF);
  const double ue = 80.0 + kF * d[0], ve = 60.0 + kF * d[1];
  cv::Point at;
  cv::minMaxLoc(pixels(*out), nullptr, nullptr, nullptr, &at);
  EXPECT_NEAR(at.x, ue, 1.0);
  EXPECT_NEAR(at.y, ve, 1.0);
  EXPECT_GT(std::hypot(ue - u0, ve - v0), 2.5) << "barrel distortion pulls it in by 2.8 px";
  // A distorted image is refused a second distortion, and a distortion that folds the image over.
  EXPECT_THROW((void)model->process(sample<Image>(0, *out)), InputError);
  EXPECT_THROW((void)make<LensDistortion>({{"k1", -8.0}})->process(sample<Image>(0, ideal)), InputError);
}

TEST(LensDirt, BlotchesDarkenAFewPlacesForTheWholeRun) {
  auto m = make<LensDirt>({{"blotch_count", 4}, {"blotch_radius", 0.05}, {"opacity", 0.8}});
  const auto a = m->process(sample<Image>(0, flat(200, 150, 180)));
  const auto b = m->process(sample<Image>(1, flat(200, 150, 180)));
  EXPECT_EQ(a->data, b->data) << "the dirt stays";
  const cv::Mat p = pixels(*a);
  const int darker = cv::countNonZero(p < 170);
  EXPECT_GT(darker, 50);
  EXPECT_LT(darker, 0.3 * 200 * 150);
  double lo = 0;
  cv::minMaxLoc(p, &lo);
  EXPECT_LT(lo, 130.0);
}

TEST(PixelDefects, DeadAndHotPixelsAtFixedPlaces) {
  auto m = make<PixelDefects>({{"dead_fraction", 0.01}, {"hot_fraction", 0.005}});
  const auto a = m->process(sample<Image>(0, flat(200, 100, 128)));
  const auto b = m->process(sample<Image>(1, flat(200, 100, 90)));
  const cv::Mat pa = pixels(*a), pb = pixels(*b);
  const int dead = cv::countNonZero(pa == 0), hot = cv::countNonZero(pa == 255);
  // 20 000 pixels: 200 dead (SE 14), 100 hot (SE 10).
  EXPECT_NEAR(dead, 200, 4 * 14);
  EXPECT_NEAR(hot, 100, 4 * 10);
  EXPECT_EQ(cv::countNonZero((pa == 0) != (pb == 0)), 0) << "the same pixels in every image";
  EXPECT_EQ(m->report()["dead_pixels"].get<int>(), dead);
  EXPECT_THROW((void)m->process(sample<Image>(2, flat(100, 100, 90))), InputError);
}

TEST(Jpeg, CompressionLeavesArtefactsButKeepsThePicture) {
  const Image board = checkerboard(128, 96);
  const auto q90 = make<Jpeg>({{"quality", 90}})->process(sample<Image>(0, board));
  const auto q10 = make<Jpeg>({{"quality", 10}})->process(sample<Image>(0, board));
  const double psnr90 = cv::PSNR(pixels(board), pixels(*q90));
  const double psnr10 = cv::PSNR(pixels(board), pixels(*q10));
  EXPECT_GT(psnr90, 30.0);
  EXPECT_LT(psnr10, psnr90 - 5.0);
  EXPECT_GT(psnr10, 15.0);
  EXPECT_NE(q90->data, board.data);
}

TEST(ImageErrorModels, RefuseDepthImagesByName) {
  auto m = make<ImageNoise>();
  Image depth = Image::make(4, 4, "32FC1");
  try {
    (void)m->process(sample<Image>(0, depth));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("32FC1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("model"), std::string::npos) << e.what();
  }
}

TEST(ImageErrorModels, DisabledTheyPassTheSameImagesThrough) {
  const std::vector<std::pair<std::string, std::string>> models{
      {"error.image_noise", "read_sigma_electrons: 50"}, {"error.exposure", "gain: 1.5"},
      {"error.vignetting", "corner_falloff: 0.5"},       {"error.blur", "defocus_radius_px: 2"},
      {"error.lens_distortion", "k1: -0.2"},             {"error.lens_dirt", "blotch_count: 5"},
      {"error.pixel_defects", "dead_fraction: 0.01"},    {"error.jpeg", "quality: 20"},
      {"error.timing.image", "latency_s: 0.05, drop_probability: 0.5"},
  };
  auto chain = [&](bool enabled) {
    std::string yaml = "seed: 1\nduration: 1\ncomponents:\n  - name: src\n    type: test.image_source\n";
    std::string connections = "connections:\n";
    std::string previous = "src.out";
    for (std::size_t k = 0; k < models.size(); ++k) {
      const std::string name = "m" + std::to_string(k);
      yaml += "  - name: " + name + "\n    type: " + models[k].first + "\n    params: {enabled: " +
              (enabled ? "true" : "false") + ", " + models[k].second + "}\n";
      connections += "  - " + previous + " -> " + name + ".in\n";
      previous = name + ".out";
    }
    yaml += "  - name: sink\n    type: test.image_sink\n" + connections + "  - " + previous + " -> sink.in\n";
    auto board = test::board_from(yaml);
    static_cast<test::Source<Image>&>(board->get("src")).value = checkerboard(64, 48);
    test::run(*board, 1.0);
    return board;
  };
  const auto off = chain(false);
  const auto& src = static_cast<test::Source<Image>&>(off->get("src")).published;
  const auto& got = static_cast<test::Sink<Image>&>(off->get("sink")).samples;
  ASSERT_EQ(got.size(), src.size());
  ASSERT_GE(got.size(), 10U);
  for (std::size_t k = 0; k < got.size(); ++k) EXPECT_EQ(got[k].payload, src[k].payload) << "the very same image";
  const auto on = chain(true);
  const auto& changed = static_cast<test::Sink<Image>&>(on->get("sink")).samples;
  ASSERT_FALSE(changed.empty());
  EXPECT_NE(changed[0].value().data, checkerboard(64, 48).data);
  EXPECT_FALSE(changed[0].value().distortion.empty());
}

}  // namespace
}  // namespace vtb::errors
