// `vtb stereo LEFT RIGHT -o DISPARITY`: the disparity stage (perception.stereo_disparity with its
// defaults and --set overrides) on one image pair, scored against a ground truth with --gt.
// `vtb stereo detect LEFT RIGHT -o DETECTIONS.png`: the stereo rock and tree detectors (their
// defaults and overrides) on the pair's disparity, drawn on the (rectified) left image.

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
#include "vtb/perception/stereo_rock_detector.hpp"
#include "vtb/perception/stereo_tree_detector.hpp"
#include "vtb/sensors/sim/camera.hpp"
#include "vtb/sensors/sim/mounted.hpp"

namespace vtb::app {

namespace {

struct StereoFlags {
  std::string left, right, calibration, out, view, gt;
  double gt_scale = 1.0;
  double threshold_px = 1.0;
  bool colour = false;
  std::vector<std::string> sets;
  // stereo detect
  std::vector<std::string> rock_sets, tree_sets;
  std::string detectors = "rocks,trees";
  double fx_px = 0.0;
  double baseline_m = 0.0;
  double height_m = 1.5;
  double pitch_rad = 0.0;
};

void add_sets(Scenario& scenario, const std::string& component, const std::string& type, const std::string& flag,
              const std::vector<std::string>& sets) {
  for (const std::string& s : sets) {
    if (s.find('=') == std::string::npos || s.find('=') == 0) {
      throw InputError(fmt::format("{} {}: expected param=value (a parameter of {})", flag, s, type), std::nullopt,
                       fmt::format("see `vtb components {}`", type));
    }
    add_override(scenario, component + "." + s);
  }
}

/// The components as a scenario would make them: their defaults, then the --set values.
std::unique_ptr<Board> stereo_board(const StereoFlags& f, const Registry& registry) {
  std::string text =
      "seed: 1\nduration: 1\ncomponents:\n  - name: stereo\n    type: perception.stereo_disparity\n"
      "  - name: rocks\n    type: perception.stereo_rock_detector\n"
      "  - name: trees\n    type: perception.stereo_tree_detector\n";
  Scenario scenario = parse_scenario(text, "vtb stereo");
  if (!f.calibration.empty()) add_override(scenario, "stereo.calibration=" + f.calibration);
  if (f.baseline_m > 0.0) add_override(scenario, fmt::format("stereo.baseline_m={}", f.baseline_m));
  add_sets(scenario, "stereo", "perception.stereo_disparity", "--set", f.sets);
  add_sets(scenario, "rocks", "perception.stereo_rock_detector", "--rock-set", f.rock_sets);
  add_sets(scenario, "trees", "perception.stereo_tree_detector", "--tree-set", f.tree_sets);
  return std::make_unique<Board>(std::move(scenario), registry);
}

/// The pair read and matched as `vtb stereo` does.
struct Matched {
  perception::StereoDisparity::Result result;
  double seconds = 0.0;
};

Matched match_pair(const StereoFlags& f, const perception::StereoDisparity& stage, double fx_px = 0.0) {
  const cv::Mat left = perception::read_stereo_image(f.left, f.colour);
  const cv::Mat right = perception::read_stereo_image(f.right, f.colour);
  if (left.size() != right.size()) {
    throw InputError(fmt::format("{} is {}x{} but {} is {}x{}", f.left, left.cols, left.rows, f.right, right.cols,
                                 right.rows));
  }
  const auto t0 = std::chrono::steady_clock::now();
  Matched m{stage.process(left, right, fx_px), 0.0};
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return m;
}

void write_png(const std::string& path, const cv::Mat& image, const std::string& flag) {
  std::vector<std::uint8_t> png;
  cv::imencode(".png", image, png);
  write_output_file(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()), flag);
}

CLI::App* add_stereo_detect_command(CLI::App& stereo) {
  auto f = std::make_shared<StereoFlags>();
  CLI::App* cmd = stereo.add_subcommand(
      "detect",
      "the stereo rock and tree detectors on a pair's disparity, drawn on the (rectified) left image; the "
      "detections as one JSON line");
  cmd->add_option("LEFT", f->left, "left image (PNG, PGM/PPM, TIFF, JPEG)")->required();
  cmd->add_option("RIGHT", f->right, "right image, the same size")->required();
  cmd->add_option("--calibration", f->calibration,
                  "stereo calibration: an OpenCV stereo .yml/.xml or EuRoC's mav0 folder; without it the pair must "
                  "be rectified and --fx-px and --baseline-m given");
  cmd->add_option("--fx-px", f->fx_px,
                  "focal length of a rectified pair [px] (without --calibration; the principal point is then the "
                  "image centre)");
  cmd->add_option("--baseline-m", f->baseline_m, "baseline of a rectified pair [m] (without --calibration)");
  cmd->add_option("--height-m", f->height_m, "the camera's height over the ground [m]: rock heights are measured "
                                            "upwards from it")
      ->capture_default_str();
  cmd->add_option("--pitch-rad", f->pitch_rad, "the camera's pitch, positive looking down [rad]")->capture_default_str();
  cmd->add_flag("--colour,--color", f->colour, "match in colour (default: grey)");
  cmd->add_option("--detectors", f->detectors, "which detectors: rocks, trees or rocks,trees")->capture_default_str();
  cmd->add_option("--set", f->sets, "override a parameter of perception.stereo_disparity: param=value (repeatable)");
  cmd->add_option("--rock-set", f->rock_sets, "override a parameter of perception.stereo_rock_detector (repeatable)");
  cmd->add_option("--tree-set", f->tree_sets, "override a parameter of perception.stereo_tree_detector (repeatable)");
  cmd->add_option("-o,--out", f->out, "the left image with the detections drawn (PNG)")->required();
  cmd->add_option("--view", f->view, "also write the colour-mapped disparity (PNG)");
  cmd->callback([f] {
    const bool rocks_on = f->detectors.find("rock") != std::string::npos;
    const bool trees_on = f->detectors.find("tree") != std::string::npos;
    if (!rocks_on && !trees_on) {
      throw InputError(fmt::format("--detectors {}: name rocks, trees or both", f->detectors));
    }
    if (f->calibration.empty() && (!(f->fx_px > 0.0) || !(f->baseline_m > 0.0))) {
      throw InputError("vtb stereo detect: without --calibration the pair must be rectified and its geometry given",
                       std::nullopt, "give --calibration FILE, or --fx-px F --baseline-m B");
    }
    check_output_file(f->out, "-o");
    if (!f->view.empty()) check_output_file(f->view, "--view");
    const Registry registry = full_registry();
    const std::unique_ptr<Board> board = stereo_board(*f, registry);
    const auto& stage = dynamic_cast<const perception::StereoDisparity&>(board->get("stereo"));
    const Matched m = match_pair(*f, stage, f->fx_px);
    const cv::Mat& d = m.result.disparity.disparity;
    cv::Mat measured = d.clone();
    measured.setTo(std::numeric_limits<float>::quiet_NaN(), m.result.disparity.valid == 0);
    perception::StereoGeometry g{f->fx_px, 0.5 * (d.cols - 1), 0.5 * (d.rows - 1), f->fx_px * f->baseline_m};
    // The camera's optical frame in base_link: a mount at that height and pitch.
    Isometry3 T = sim::mount_transform(0.0, 0.0, f->height_m, 0.0, f->pitch_rad, 0.0) * sim::CameraSensor::T_sensor_optical();
    if (const auto& rect = stage.rectifier()) {
      g = {rect->focal_px(), rect->cx_px(), rect->cy_px(), rect->focal_px() * rect->baseline_m()};
      // The rectified camera is the raw left one turned by R1.
      Mat3 R_raw_rect;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) R_raw_rect(i, j) = rect->R1().at<double>(j, i);
      }
      T.linear() = T.linear() * R_raw_rect;
    }
    std::vector<perception::StereoRock> rocks;
    LandmarkObservations trees;
    if (rocks_on) {
      const auto& detector = dynamic_cast<const perception::StereoRockDetector&>(board->get("rocks"));
      rocks = perception::detect_stereo_rocks(measured, g, T, detector.options());
    }
    if (trees_on) {
      const auto& detector = dynamic_cast<const perception::StereoTreeDetector&>(board->get("trees"));
      trees = perception::detect_stereo_trees(measured, g, T, detector.options());
    }
    cv::Mat canvas;
    if (m.result.left.channels() == 1) {
      cv::cvtColor(m.result.left, canvas, cv::COLOR_GRAY2BGR);
    } else {
      canvas = m.result.left.clone();
    }
    nlohmann::json detections = nlohmann::json::array();
    std::vector<LandmarkObservation> drawn;
    std::vector<cv::RotatedRect> outlines;
    for (const perception::StereoRock& r : rocks) {
      drawn.push_back(r.landmark);
      outlines.push_back(r.ellipse);
      detections.push_back({{"class", "rock"}, {"x_m", r.landmark.x_m}, {"y_m", r.landmark.y_m},
                            {"range_m", std::hypot(r.landmark.x_m, r.landmark.y_m)}, {"diameter_m", r.landmark.diameter_m},
                            {"u_px", r.ellipse.center.x}, {"v_px", r.ellipse.center.y}});
    }
    const Isometry3 T_optical_base = T.inverse();
    for (const LandmarkObservation& t : trees.landmarks) {
      drawn.push_back(t);
      const Vec3 p = T_optical_base * Vec3(t.x_m, t.y_m, 0.0);
      detections.push_back({{"class", "tree"}, {"x_m", t.x_m}, {"y_m", t.y_m}, {"range_m", t.range_m},
                            {"diameter_m", t.diameter_m}, {"u_px", g.cx_px + g.fx_px * p.x() / p.z()}});
    }
    perception::draw_stereo_detections(canvas, drawn, outlines, g, T);
    write_png(f->out, canvas, "-o");
    if (!f->view.empty()) {
      const double max_d = stage.options().min_disparity_px + stage.options().num_disparities;
      write_png(f->view, perception::disparity_view(d, m.result.disparity.valid, max_d), "--view");
    }
    std::cout << nlohmann::json{{"left", f->left}, {"rocks", rocks.size()}, {"trees", trees.landmarks.size()},
                                {"disparity_seconds", m.seconds}, {"detections", detections}}
                     .dump()
              << "\n";
  });
  return cmd;
}

}  // namespace

void add_stereo_command(CLI::App& app) {
  auto f = std::make_shared<StereoFlags>();
  CLI::App* cmd = app.add_subcommand(
      "stereo",
      "dense disparity of a stereo pair with perception.stereo_disparity's defaults (rectified first with "
      "--calibration); with --gt, the Middlebury bad-pixel rates as one JSON line");
  cmd->add_option("LEFT", f->left, "left image (PNG, PGM/PPM, TIFF, JPEG)");
  cmd->add_option("RIGHT", f->right, "right image, the same size");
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
  CLI::App* detect = add_stereo_detect_command(*cmd);
  cmd->callback([f, detect] {
    if (detect->parsed()) return;
    if (f->left.empty() || f->right.empty()) {
      throw InputError("vtb stereo: give LEFT and RIGHT images", std::nullopt,
                       "vtb stereo LEFT RIGHT -o DISPARITY.pfm, or vtb stereo detect LEFT RIGHT -o DETECTIONS.png");
    }
    if (f->out.empty() && f->gt.empty() && f->view.empty()) {
      throw InputError("vtb stereo: nothing to do", std::nullopt, "give -o DISPARITY.pfm, --view VIEW.png or --gt GT");
    }
    if (!f->out.empty()) check_output_file(f->out, "-o");
    if (!f->view.empty()) check_output_file(f->view, "--view");
    const Registry registry = full_registry();
    const std::unique_ptr<Board> board = stereo_board(*f, registry);
    const auto& stage = dynamic_cast<const perception::StereoDisparity&>(board->get("stereo"));
    const Matched m = match_pair(*f, stage);
    const perception::StereoDisparity::Result& r = m.result;
    const double seconds = m.seconds;
    const cv::Mat& d = r.disparity.disparity;
    if (!f->out.empty()) perception::write_disparity(f->out, d);
    if (!f->view.empty()) {
      const double max_d = stage.options().min_disparity_px + stage.options().num_disparities;
      write_png(f->view, perception::disparity_view(d, r.disparity.valid, max_d), "--view");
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
