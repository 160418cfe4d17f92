#include "vtb/perception/stereo_rock_detector.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "vtb/core/error.hpp"
#include "vtb/perception/local_ground.hpp"
#include "vtb/perception/tree_detector.hpp"

namespace vtb::perception {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError(what);
}

template <class T>
T quantile_of(std::vector<T>& v, double q) {
  const auto k = static_cast<std::ptrdiff_t>(std::floor(q * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[static_cast<std::size_t>(k)];
}

bool inside(const cv::RotatedRect& e, double x, double y) {
  const double t = e.angle * CV_PI / 180.0;
  const double dx = x - e.center.x;
  const double dy = y - e.center.y;
  const double u = dx * std::cos(t) + dy * std::sin(t);
  const double v = -dx * std::sin(t) + dy * std::cos(t);
  const double a = 0.5 * e.size.width;
  const double b = 0.5 * e.size.height;
  return a > 0.0 && b > 0.0 && (u * u) / (a * a) + (v * v) / (b * b) <= 1.0;
}

}  // namespace

void StereoRockDetectorOptions::validate() const {
  require(fill_block_px >= 1 && fill_block_px % 2 == 1,
          fmt::format("fill_block_px must be odd and >= 1 (got {})", fill_block_px));
  require(edge_threshold > 0.0, fmt::format("edge_threshold must be > 0 (got {})", edge_threshold));
  require(weak_edge_fraction > 0.0 && weak_edge_fraction <= 1.0,
          fmt::format("weak_edge_fraction must lie in (0, 1] (got {})", weak_edge_fraction));
  require(contour_tolerance > 0.0 && contour_tolerance < 1.0,
          fmt::format("contour_tolerance must lie in (0, 1) (got {})", contour_tolerance));
  require(min_contour_px >= 5, fmt::format("min_contour_px must be >= 5, an ellipse's least (got {})", min_contour_px));
  require(min_rock_px >= 1, fmt::format("min_rock_px must be >= 1 (got {})", min_rock_px));
  require(min_diameter_m > 0.0 && max_diameter_m > min_diameter_m,
          fmt::format("need 0 < min_diameter_m < max_diameter_m (got {} and {})", min_diameter_m, max_diameter_m));
  require(min_height_m >= 0.0 && max_height_m > min_height_m,
          fmt::format("need 0 <= min_height_m < max_height_m (got {} and {})", min_height_m, max_height_m));
  require(ground_stride_px >= 1, fmt::format("ground_stride_px must be >= 1 (got {})", ground_stride_px));
  require(ground_cell_m > 0.0 && ground_radius_m >= ground_cell_m,
          fmt::format("need 0 < ground_cell_m <= ground_radius_m (got {} and {})", ground_cell_m, ground_radius_m));
  require(ground_iterations >= 0, "ground_iterations must be >= 0");
  require(ground_quantile >= 0.0 && ground_quantile < 1.0,
          fmt::format("ground_quantile must lie in [0, 1) (got {})", ground_quantile));
  require(above_ground_m > 0.0, fmt::format("above_ground_m must be > 0 (got {})", above_ground_m));
  require(min_height_ratio >= 0.0, fmt::format("min_height_ratio must be >= 0 (got {})", min_height_ratio));
  require(max_range_m > 0.0, fmt::format("max_range_m must be > 0 (got {})", max_range_m));
  require(edge_fattening_px >= 0.0, fmt::format("edge_fattening_px must be >= 0 (got {})", edge_fattening_px));
  require(centre_depth_fraction >= 0.0 && centre_depth_fraction <= 1.0,
          fmt::format("centre_depth_fraction must lie in [0, 1] (got {})", centre_depth_fraction));
  require(disparity_sigma_px > 0.0 && column_sigma_px > 0.0 && min_sigma_m >= 0.0,
          "disparity_sigma_px and column_sigma_px must be > 0, min_sigma_m >= 0");
}

std::vector<StereoRock> detect_stereo_rocks(const cv::Mat& input_disparity, const StereoGeometry& g,
                                            const Isometry3& T_base_optical, const StereoRockDetectorOptions& o,
                                            const cv::Mat* object_ids, StereoRockStats* stats) {
  StereoRockStats local;
  StereoRockStats& st = stats != nullptr ? *stats : local;
  ++st.images;
  if (input_disparity.type() != CV_32F) throw InputError("a disparity image must be 32FC1");
  g.validate();
  const bool with_ids =
      object_ids != nullptr && object_ids->size() == input_disparity.size() && object_ids->type() == CV_32S;
  const int rows = input_disparity.rows;
  const int cols = input_disparity.cols;
  std::vector<StereoRock> rocks;
  if (rows < 3 || cols < 3) return rocks;

  // A pixel whose match would lie left of the right image (x - d < 0) was not seen by the right
  // camera: its estimate (the padded border of the disparity stage) is no measurement.
  cv::Mat disparity = input_disparity.clone();
  cv::Mat unseen(disparity.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < rows; ++y) {
    auto* row = disparity.ptr<float>(y);
    for (int x = 0; x < cols; ++x) {
      if (static_cast<float>(x) < row[x]) {
        row[x] = std::numeric_limits<float>::quiet_NaN();
        unseen.at<std::uint8_t>(y, x) = 1;
      }
    }
  }
  // 1. Unknown pixels take the maximum disparity of the block around them.
  cv::Mat measured = disparity.clone();
  cv::Mat known = measured > 0.0F;  // false for NaN
  measured.setTo(0.0F, ~known);
  cv::Mat filled;
  cv::dilate(measured, filled, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(o.fill_block_px, o.fill_block_px)));
  measured.copyTo(filled, known);

  // 2. Edges: the Sobel gradient relative to the foreground disparity of the 3x3 neighbourhood,
  // where the whole neighbourhood has a disparity.
  cv::Mat foreground;
  cv::dilate(filled, foreground, cv::Mat());
  cv::Mat gx;
  cv::Mat gy;
  cv::Sobel(filled, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  // Edges need a disparity all around, and none next to the unseen border (the fill there is no
  // object's).
  cv::Mat complete;
  cv::erode(filled > 0.0F, complete, cv::Mat());
  cv::Mat near_unseen;
  cv::dilate(unseen, near_unseen,
             cv::getStructuringElement(cv::MORPH_RECT, cv::Size(o.fill_block_px + 2, o.fill_block_px + 2)));
  complete.setTo(0, near_unseen);
  cv::Sobel(filled, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
  const double min_disparity = g.fb_px_m / o.max_range_m;
  std::vector<int> edges;  // strong edge pixels (contour seeds), indices y * cols + x
  cv::Mat is_edge(disparity.size(), CV_8U, cv::Scalar(0));  // 1: weak, 2: strong
  for (int y = 1; y + 1 < rows; ++y) {
    for (int x = 1; x + 1 < cols; ++x) {
      const float f = foreground.at<float>(y, x);
      if (complete.at<std::uint8_t>(y, x) == 0 || !(f >= min_disparity)) continue;
      const float grad = std::hypot(gx.at<float>(y, x), gy.at<float>(y, x));
      if (grad < o.weak_edge_fraction * o.edge_threshold * f) continue;
      if (grad < o.edge_threshold * f) {
        is_edge.at<std::uint8_t>(y, x) = 1;
        continue;
      }
      is_edge.at<std::uint8_t>(y, x) = 2;
      edges.push_back(y * cols + x);
    }
  }
  st.edge_pixels += edges.size();

  // The local ground under the measured points (every ground_stride_px-th pixel), as the laser
  // rock detector estimates it (local_ground.hpp).
  const Mat3 R = T_base_optical.linear();
  const Vec3 camera = T_base_optical.translation();
  auto point_at = [&](double x, double y, double z) {
    return Vec3(camera + R * Vec3((x - g.cx_px) / g.fx_px * z, (y - g.cy_px) / g.fx_px * z, z));
  };
  const double ground_reach = o.max_range_m + o.ground_radius_m;
  std::vector<Vec3> ground_points;
  for (int y = 0; y < rows; y += o.ground_stride_px) {
    for (int x = 0; x < cols; x += o.ground_stride_px) {
      const float d = disparity.at<float>(y, x);
      if (!(d > 0.0F)) continue;
      const Vec3 p = point_at(x, y, g.fb_px_m / d);
      if ((p.head<2>() - camera.head<2>()).norm() <= ground_reach) ground_points.push_back(p);
    }
  }
  LocalGround ground(ground_points, camera.head<2>(), ground_reach,
                     GroundOptions{o.ground_cell_m, o.ground_radius_m, o.ground_iterations, o.ground_quantile});
  // Height of each measured pixel's point over the local ground, computed on first use.
  constexpr float kUnknown = -std::numeric_limits<float>::infinity();
  cv::Mat above(disparity.size(), CV_32F, cv::Scalar(kUnknown));
  auto height_above = [&](int x, int y) {
    float& h = above.at<float>(y, x);
    if (h == kUnknown) {
      const float d = disparity.at<float>(y, x);
      if (!(d > 0.0F)) {
        h = std::numeric_limits<float>::quiet_NaN();
      } else {
        const Vec3 p = point_at(x, y, g.fb_px_m / d);
        h = static_cast<float>(p.z() - ground.height_at(p.head<2>()));
      }
    }
    return h;
  };

  // 3. Contours, nearest first.
  std::stable_sort(edges.begin(), edges.end(), [&](int a, int b) {
    return foreground.at<float>(a / cols, a % cols) > foreground.at<float>(b / cols, b % cols);
  });
  cv::Mat taken(disparity.size(), CV_8U, cv::Scalar(0));  // edge pixels in a contour
  cv::Mat owned(disparity.size(), CV_8U, cv::Scalar(0));  // pixels of a rock found
  std::vector<cv::Point> stack;
  std::vector<cv::Point> contour;
  std::vector<cv::Point> region;
  std::vector<float> rock_d;
  std::vector<float> rock_h;
  std::vector<std::uint32_t> ids;
  const float above_ground = static_cast<float>(o.above_ground_m);
  std::vector<std::size_t> pixels;  // per rock found: its pixel count
  std::vector<char> cut_off;        // per rock found: cut by a border
  for (const int index : edges) {
    const int y0 = index / cols;
    const int x0 = index % cols;
    if (taken.at<std::uint8_t>(y0, x0) != 0) continue;
    const float seed = foreground.at<float>(y0, x0);
    const float tol = static_cast<float>(o.contour_tolerance) * seed;
    contour.clear();
    stack.clear();
    stack.emplace_back(x0, y0);
    taken.at<std::uint8_t>(y0, x0) = 1;
    while (!stack.empty()) {
      const cv::Point p = stack.back();
      stack.pop_back();
      contour.push_back(p);
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const cv::Point q(p.x + dx, p.y + dy);
          if (q.x < 0 || q.y < 0 || q.x >= cols || q.y >= rows) continue;
          if (is_edge.at<std::uint8_t>(q) == 0 || taken.at<std::uint8_t>(q) != 0) continue;
          if (std::abs(foreground.at<float>(q) - seed) > tol) continue;
          taken.at<std::uint8_t>(q) = 1;
          stack.push_back(q);
        }
      }
    }
    if (static_cast<int>(contour.size()) < o.min_contour_px) continue;
    ++st.contours;

    // 4. The rock the contour outlines: from its foreground pixels, the 4-connected pixels at its
    // depth or nearer that stand above the local ground, within a window below and beside the
    // contour (a rock's face reaches down from its top edge to its foot; the ground in front of
    // it is nearer but not above the ground, the ground behind it is farther).
    const cv::Rect box = cv::boundingRect(contour);
    const int margin = std::max(5, box.width / 2);
    const cv::Rect window = cv::Rect(box.x - margin, box.y - 2, box.width + 2 * margin, box.height + 2 * box.width + 8) &
                            cv::Rect(0, 0, cols, rows);
    auto joins = [&](const cv::Point& q) {
      if (!window.contains(q) || owned.at<std::uint8_t>(q) != 0) return false;
      const float d = disparity.at<float>(q);
      if (!(d >= seed - tol)) return false;
      return height_above(q.x, q.y) >= above_ground;  // false for NaN
    };
    region.clear();
    stack.clear();
    for (const cv::Point& p : contour) {
      if (!joins(p)) continue;
      owned.at<std::uint8_t>(p) = 2;
      stack.push_back(p);
    }
    while (!stack.empty()) {
      const cv::Point p = stack.back();
      stack.pop_back();
      region.push_back(p);
      for (const cv::Point d : {cv::Point(1, 0), cv::Point(-1, 0), cv::Point(0, 1), cv::Point(0, -1)}) {
        const cv::Point q = p + d;
        if (!joins(q)) continue;
        owned.at<std::uint8_t>(q) = 2;
        stack.push_back(q);
      }
    }
    // Region pixels are marked 2 while the rock is undecided: a rejected one gives them back.
    auto release = [&] {
      for (const cv::Point& p : region) owned.at<std::uint8_t>(p) = 0;
    };
    if (static_cast<int>(region.size()) < o.min_rock_px) {
      ++st.too_few_pixels;
      release();
      continue;
    }
    // A rock cut by the image border (or by the border the right camera does not see) is kept,
    // with the size and centre of its part in view, and counted.
    const bool cut = std::any_of(region.begin(), region.end(), [&](const cv::Point& p) {
      return p.x == 0 || p.y == 0 || p.x == cols - 1 || p.y == rows - 1 || near_unseen.at<std::uint8_t>(p) != 0;
    });

    // 5. The ellipse of the region (its second moments: a filled ellipse with semi-axis a has a
    // variance of a² / 4 along it) and the median depth of its pixels: the range.
    double mu = 0.0;
    double mv = 0.0;
    int x_min = cols;
    int x_max = -1;
    rock_d.clear();
    rock_h.clear();
    ids.clear();
    for (const cv::Point& p : region) {
      mu += p.x;
      mv += p.y;
      x_min = std::min(x_min, p.x);
      x_max = std::max(x_max, p.x);
      rock_d.push_back(disparity.at<float>(p));
      rock_h.push_back(above.at<float>(p));
      if (with_ids) ids.push_back(static_cast<std::uint32_t>(object_ids->at<std::int32_t>(p)));
    }
    const double n = static_cast<double>(region.size());
    mu /= n;
    mv /= n;
    double suu = 0.0;
    double svv = 0.0;
    double suv = 0.0;
    for (const cv::Point& p : region) {
      suu += (p.x - mu) * (p.x - mu);
      svv += (p.y - mv) * (p.y - mv);
      suv += (p.x - mu) * (p.y - mv);
    }
    suu /= n;
    svv /= n;
    suv /= n;
    const double mean_eig = 0.5 * (suu + svv);
    const double spread = std::hypot(0.5 * (suu - svv), suv);
    const double angle = 0.5 * std::atan2(2.0 * suv, suu - svv);
    const cv::RotatedRect ellipse(cv::Point2f(static_cast<float>(mu), static_cast<float>(mv)),
                                  cv::Size2f(static_cast<float>(4.0 * std::sqrt(mean_eig + spread)),
                                             static_cast<float>(4.0 * std::sqrt(std::max(mean_eig - spread, 0.25)))),
                                  static_cast<float>(angle * 180.0 / CV_PI));
    const double z = g.fb_px_m / static_cast<double>(median_in_place(rock_d));

    // 6. Size and height. The pixels stand above_ground_m over the ground: for a rock of
    // elliptical profile and height h, their width is the rock's times sqrt(1 - (t / h)²) (t the
    // threshold), which is undone (at most by a factor of 1.5).
    const double w = std::max(1.0, static_cast<double>(x_max - x_min + 1) - o.edge_fattening_px);
    const double height = quantile_of(rock_h, 0.95);
    const double lowest = quantile_of(rock_h, 0.05);
    const double cut_ratio = o.above_ground_m / std::max(height, 1e-6);
    const double diameter =
        diameter_from_silhouette(w, z, g.fx_px) / std::sqrt(std::max(1.0 - cut_ratio * cut_ratio, 1.0 / 2.25));
    if (!(z <= o.max_range_m) || !(diameter >= o.min_diameter_m && diameter <= o.max_diameter_m)) {
      ++st.rejected_size;
      release();
      continue;
    }
    // A rock stands on the ground: its region reaches down to it (a patch of wrong disparities,
    // in the sky or on a slope, floats).
    if (!(height >= o.min_height_m && height <= o.max_height_m) || height < o.min_height_ratio * diameter ||
        lowest > o.above_ground_m + 0.25 * height) {
      ++st.rejected_height;
      release();
      continue;
    }
    // 7. Inside a nearer rock's ellipse: a part of it.
    if (std::any_of(rocks.begin(), rocks.end(),
                    [&](const StereoRock& r) { return inside(r.ellipse, ellipse.center.x, ellipse.center.y); })) {
      ++st.inside_nearer;
      release();
      continue;
    }
    std::optional<LandmarkObservation> obs = observe_behind_surface(
        "rock", mu, mv, z, o.centre_depth_fraction * 0.5 * diameter, g, T_base_optical,
        StereoSigmas{o.disparity_sigma_px, o.column_sigma_px, o.min_sigma_m});
    if (!obs) {
      release();
      continue;
    }
    obs->diameter_m = diameter;
    for (const cv::Point& p : region) owned.at<std::uint8_t>(p) = 1;
    if (!ids.empty()) {
      const std::uint32_t best = most_frequent_id(ids);
      obs->truth_id = best == 0xFFFFFFFFU ? 0 : best;  // the sky is no object
    }
    rocks.push_back({ellipse, std::move(*obs)});
    pixels.push_back(region.size());
    cut_off.push_back(cut ? 1 : 0);
  }
  // 8. One rock can give two candidates (a bulging front face has an edge of its own below the
  // top edge): of candidates whose footprints overlap, the one with the most pixels stays.
  std::vector<std::size_t> order(rocks.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return pixels[a] > pixels[b]; });
  std::vector<char> keep(rocks.size(), 0);
  for (const std::size_t i : order) {
    const LandmarkObservation& c = rocks[i].landmark;
    keep[i] = std::none_of(order.begin(), order.end(), [&](std::size_t k) {
      const LandmarkObservation& o2 = rocks[k].landmark;
      return keep[k] != 0 && std::hypot(c.x_m - o2.x_m, c.y_m - o2.y_m) < 0.5 * (c.diameter_m + o2.diameter_m);
    });
    if (keep[i] == 0) ++st.merged;
  }
  std::vector<StereoRock> kept;
  for (std::size_t i = 0; i < rocks.size(); ++i) {
    if (keep[i] == 0) continue;
    kept.push_back(std::move(rocks[i]));  // still nearest first
    st.at_border += static_cast<std::uint64_t>(cut_off[i]);
  }
  st.detections += kept.size();
  return kept;
}

// ---- component ----

StereoRockDetector::StereoRockDetector(const ComponentContext& ctx)
    : StereoLandmarkDetector(ctx, "detected rocks in the robot frame (class rock)") {
  bind("fill_block_px", options_.fill_block_px).unit("px").range(1, 101)
      .doc("an unknown disparity takes the largest of this block around it (odd): occlusion borders go to the "
           "foreground");
  bind("edge_threshold", options_.edge_threshold).unit("1/px").range(1e-4, 10.0)
      .doc("an edge pixel's Sobel gradient of the disparity, relative to its neighbourhood's largest disparity");
  bind("weak_edge_fraction", options_.weak_edge_fraction).range(0.01, 1.0)
      .doc("edge pixels down to this fraction of edge_threshold continue a contour (hysteresis), but do not start "
           "one");
  bind("contour_tolerance", options_.contour_tolerance).range(1e-3, 0.99)
      .doc("relative difference of the foreground disparity to a contour's (nearest) seed pixel that still joins it");
  bind("min_contour_px", options_.min_contour_px).unit("px").range(5, 1000000).doc("fewest edge pixels of a contour");
  bind("min_rock_px", options_.min_rock_px).unit("px").range(1, 1000000)
      .doc("fewest pixels of a rock (at its contour's depth or nearer, above the ground)");
  bind("ground_stride_px", options_.ground_stride_px).unit("px").range(1, 64)
      .doc("every this many pixels in each direction give a point for the local ground estimate");
  bind("ground_cell_m", options_.ground_cell_m).unit("m").range(1e-3, 100.0).doc("cell of the lowest-point ground grid");
  bind("ground_radius_m", options_.ground_radius_m).unit("m").range(1e-3, 1000.0)
      .doc("neighbourhood of the local ground plane fit");
  bind("ground_iterations", options_.ground_iterations).range(0, 100).doc("lower-envelope refits of the ground plane");
  bind("ground_quantile", options_.ground_quantile).range(0.0, 1.0)
      .doc("a ground cell's height: this quantile of its points' heights (0: the lowest; stereo points are noisy)");
  bind("above_ground_m", options_.above_ground_m).unit("m").range(1e-4, 100.0)
      .doc("a rock's pixels stand higher than this over the local ground");
  bind("min_diameter_m", options_.min_diameter_m).unit("m").range(1e-3, 100.0).doc("smallest accepted rock diameter");
  bind("max_diameter_m", options_.max_diameter_m).unit("m").range(1e-3, 100.0).doc("largest accepted rock diameter");
  bind("min_height_m", options_.min_height_m).unit("m").range(0.0, 100.0)
      .doc("least height of a rock over the ground below it");
  bind("max_height_m", options_.max_height_m).unit("m").range(1e-3, 100.0).doc("greatest height of a rock");
  bind("min_height_ratio", options_.min_height_ratio).range(0.0, 10.0)
      .doc("least height over diameter of a rock (ridges and crater rims of the terrain are wide and low)");
  bind("max_range_m", options_.max_range_m).unit("m").range(0.1, 1e4).doc("farther rocks are ignored (depth)");
  bind("edge_fattening_px", options_.edge_fattening_px).unit("px").range(0.0, 100.0)
      .doc("taken off a rock's width in the image (block matching widens silhouettes)");
  bind("centre_depth_fraction", options_.centre_depth_fraction).range(0.0, 1.0)
      .doc("the centre lies this fraction of the radius behind the visible surface at the median depth");
  bind("disparity_sigma_px", options_.disparity_sigma_px).unit("px").range(1e-4, 100.0)
      .doc("σ of a rock's median disparity (range covariance)");
  bind("column_sigma_px", options_.column_sigma_px).unit("px").range(1e-4, 100.0)
      .doc("σ of a rock's centre column (bearing covariance)");
  bind("min_sigma_m", options_.min_sigma_m).unit("m").range(0.0, 10.0).doc("added in quadrature to the position σ");
}

void StereoRockDetector::configure() { configure_detector(options_); }

LandmarkObservations StereoRockDetector::detect(const cv::Mat& disparity, const StereoGeometry& geometry,
                                                const Isometry3& T_base_optical, const cv::Mat* object_ids) {
  LandmarkObservations out;
  for (StereoRock& r : detect_stereo_rocks(disparity, geometry, T_base_optical, options_, object_ids, &stats_)) {
    out.landmarks.push_back(std::move(r.landmark));
    outlines_.push_back(r.ellipse);
  }
  return out;
}

nlohmann::json StereoRockDetector::detector_report() const {
  return {{"images", stats_.images},
          {"edge_pixels", stats_.edge_pixels},
          {"contours", stats_.contours},
          {"too_few_pixels", stats_.too_few_pixels},
          {"at_border", stats_.at_border},
          {"rejected_size", stats_.rejected_size},
          {"rejected_height", stats_.rejected_height},
          {"inside_nearer", stats_.inside_nearer},
          {"merged", stats_.merged},
          {"detections", stats_.detections}};
}

}  // namespace vtb::perception
