// `vtb stereo LEFT RIGHT -o DISPARITY`: the disparity stage (perception.stereo_disparity with its
// defaults and --set overrides) on one image pair, scored against a ground truth with --gt.

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "commands.hpp"
#include "modules.hpp"
#include "vtb/board/board.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/perception/stereo_disparity.hpp"

namespace vtb::app {

namespace {

struct StereoFlags {
  std::string left, right, calibration, out, view, gt;
  double gt_scale = 1.0;
  double threshold_px = 1.0;
  bool colour = false;
  std::vector<std::string> sets;
};

/// The component as a scenario would make it: its defaults, then the --set values.
std::unique_ptr<Board> stereo_board(const StereoFlags& f, const Registry& registry) {
  std::string text =
      "seed: 1\nduration: 1\ncomponents:\n  - name: stereo\n    type: perception.stereo_disparity\n";
  Scenario scenario = parse_scenario(text, "vtb stereo");
  if (!f.calibration.empty()) add_override(scenario, "stereo.calibration=" + f.calibration);
  for (const std::string& s : f.sets) {
    if (s.find('=') == std::string::npos || s.find('=') == 0) {
      throw InputError(fmt::format("--set {}: expected param=value (a parameter of perception.stereo_disparity)", s),
                       std::nullopt, "see `vtb components perception.stereo_disparity`");
    }
    add_override(scenario, "stereo." + s);
  }
  return std::make_unique<Board>(std::move(scenario), registry);
}

/// Disparity colour-mapped (turbo, 0 .. the 99th percentile of the matched disparities, at most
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

}  // namespace

void add_stereo_command(CLI::App& app) {
  auto f = std::make_shared<StereoFlags>();
  CLI::App* cmd = app.add_subcommand(
      "stereo",
      "dense disparity of a stereo pair with perception.stereo_disparity's defaults (rectified first with "
      "--calibration); with --gt, the Middlebury bad-pixel rates as one JSON line");
  cmd->add_option("LEFT", f->left, "left image (PNG, PGM/PPM, TIFF, JPEG)")->required();
  cmd->add_option("RIGHT", f->right, "right image, the same size")->required();
  cmd->add_option("--calibration", f->calibration,
                  "stereo calibration: an OpenCV stereo .yml/.xml or EuRoC's mav0 folder; without it the pair must "
                  "be rectified");
  cmd->add_option("--set", f->sets,
                  "override a parameter of perception.stereo_disparity: param=value (repeatable), e.g. "
                  "--set num_disparities=128");
  cmd->add_option("-o,--out", f->out,
                  "disparity file: .pfm (float, NaN = none) or .png (16-bit, 256 x disparity, 0 = none)");
  cmd->add_option("--view", f->view,
                  "also write a colour-mapped view (PNG, turbo up to the 99th percentile of the matched disparities; "
                  "black: none, darker: filled)");
  cmd->add_option("--gt", f->gt, "ground-truth disparity of the left image (0 = unknown)");
  cmd->add_option("--gt-scale", f->gt_scale,
                  "the ground truth's values per pixel of disparity (Middlebury: 4 Cones PNG, 8 Venus, 16 Tsukuba)")
      ->capture_default_str();
  cmd->add_option("--threshold", f->threshold_px, "bad-pixel threshold [px]")->capture_default_str();
  cmd->add_flag("--colour,--color", f->colour, "match in colour (default: grey)");
  cmd->callback([f] {
    if (f->out.empty() && f->gt.empty() && f->view.empty()) {
      throw InputError("vtb stereo: nothing to do", std::nullopt, "give -o DISPARITY.pfm, --view VIEW.png or --gt GT");
    }
    if (!f->out.empty()) check_output_file(f->out, "-o");
    if (!f->view.empty()) check_output_file(f->view, "--view");
    const Registry registry = full_registry();
    const std::unique_ptr<Board> board = stereo_board(*f, registry);
    const auto& stage = dynamic_cast<const perception::StereoDisparity&>(board->get("stereo"));
    const cv::Mat left = perception::read_stereo_image(f->left, f->colour);
    const cv::Mat right = perception::read_stereo_image(f->right, f->colour);
    if (left.size() != right.size()) {
      throw InputError(fmt::format("{} is {}x{} but {} is {}x{}", f->left, left.cols, left.rows, f->right, right.cols,
                                   right.rows));
    }
    const auto t0 = std::chrono::steady_clock::now();
    const perception::StereoDisparity::Result r = stage.process(left, right);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const cv::Mat& d = r.disparity.disparity;
    if (!f->out.empty()) perception::write_disparity(f->out, d);
    if (!f->view.empty()) {
      const double max_d = stage.options().min_disparity_px + stage.options().num_disparities;
      std::vector<std::uint8_t> png;
      cv::imencode(".png", disparity_view(d, r.disparity.valid, max_d), png);
      write_output_file(f->view, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()), "--view");
    }
    const double matched = static_cast<double>(cv::countNonZero(r.disparity.valid)) / static_cast<double>(d.total());
    if (!f->gt.empty()) {
      const cv::Mat gt = perception::read_disparity(f->gt, f->gt_scale);
      if (gt.size() != d.size()) {
        throw InputError(fmt::format("{} is {}x{} but the disparity {}x{} (rectified with --calibration?)", f->gt,
                                     gt.cols, gt.rows, d.cols, d.rows));
      }
      const perception::DisparityScore s = perception::score_disparity(d, gt, f->threshold_px);
      const nlohmann::json j = {{"left", f->left},
                                {"threshold_px", f->threshold_px},
                                {"bad_all", s.bad_all},
                                {"bad_nonocc", s.bad_nonocc},
                                {"coverage", s.coverage},
                                {"matched_fraction", matched},
                                {"gt_pixels", s.gt_pixels},
                                {"nonocc_pixels", s.nonocc_pixels},
                                {"seconds", seconds}};
      std::cout << j.dump() << "\n";
    } else {
      fmt::print("{}x{} disparity in {:.3f} s, {:.1f} % of the pixels matched{}{}\n", d.cols, d.rows, seconds,
                 100.0 * matched, f->out.empty() ? "" : "; written to " + f->out,
                 f->view.empty() ? "" : "; view in " + f->view);
    }
  });
}

}  // namespace vtb::app
