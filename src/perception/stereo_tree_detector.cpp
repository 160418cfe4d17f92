#include "vtb/perception/stereo_tree_detector.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "vtb/core/error.hpp"
#include "vtb/perception/tree_detector.hpp"

namespace vtb::perception {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError(what);
}

struct Region {
  int top = 0, bottom = 0;            // rows, inclusive
  std::vector<int> row_min, row_max;  // per row from top: columns (row_min > row_max: none)
};

}  // namespace

void StereoTreeDetectorOptions::validate() const {
  require(region_tolerance > 0.0 && region_tolerance < 1.0,
          fmt::format("region_tolerance must lie in (0, 1) (got {})", region_tolerance));
  require(min_height_m > 0.0, fmt::format("min_height_m must be > 0 (got {})", min_height_m));
  require(min_height_px >= 2 && min_width_px >= 1,
          fmt::format("need min_height_px >= 2 and min_width_px >= 1 (got {} and {})", min_height_px, min_width_px));
  require(max_aspect > 0.0, fmt::format("max_aspect must be > 0 (got {})", max_aspect));
  require(min_diameter_m > 0.0 && max_diameter_m > min_diameter_m,
          fmt::format("need 0 < min_diameter_m < max_diameter_m (got {} and {})", min_diameter_m, max_diameter_m));
  require(max_range_m > 0.0, fmt::format("max_range_m must be > 0 (got {})", max_range_m));
  require(merge_distance_m >= 0.0, fmt::format("merge_distance_m must be >= 0 (got {})", merge_distance_m));
  require(edge_fattening_px >= 0.0, fmt::format("edge_fattening_px must be >= 0 (got {})", edge_fattening_px));
  require(disparity_sigma_px > 0.0 && column_sigma_px > 0.0 && min_sigma_m >= 0.0,
          "disparity_sigma_px and column_sigma_px must be > 0, min_sigma_m >= 0");
}

LandmarkObservations detect_stereo_trees(const cv::Mat& disparity, const StereoGeometry& g,
                                         const Isometry3& T_base_optical, const StereoTreeDetectorOptions& o,
                                         const cv::Mat* object_ids, StereoTreeStats* stats) {
  StereoTreeStats local;
  StereoTreeStats& st = stats != nullptr ? *stats : local;
  ++st.images;
  if (disparity.type() != CV_32F) throw InputError("a disparity image must be 32FC1");
  g.validate();
  const bool with_ids = object_ids != nullptr && object_ids->size() == disparity.size() && object_ids->type() == CV_32S;
  const int rows = disparity.rows;
  const int cols = disparity.cols;
  cv::Mat visited(disparity.size(), CV_8U, cv::Scalar(0));
  std::vector<cv::Point> stack;
  LandmarkObservations out;
  struct Candidate {
    LandmarkObservation obs;
    std::size_t pixels = 0;
  };
  std::vector<Candidate> candidates;
  const Vec3 camera = T_base_optical.translation();
  const double min_disparity = g.fb_px_m / o.max_range_m;

  // Every pixel's point's distance ahead of the camera along the horizontal projection of its
  // optical axis (in base_link's x-y plane): a vertical trunk (or a wall facing the camera) has one
  // along its whole height whatever the camera's pitch, while the ground's grows row by row. For a
  // level camera it is the depth z itself.
  cv::Mat horizontal(disparity.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  cv::Mat up(disparity.size(), CV_32F, cv::Scalar(0.0F));  // height of the point in base_link
  const Mat3 R = T_base_optical.linear();
  Vec2 ahead(R(0, 2), R(1, 2));
  if (ahead.norm() < 1e-6) throw InputError("the stereo tree detector needs a camera that does not look straight up or down");
  ahead.normalize();
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const float dv = disparity.at<float>(y, x);
      if (!(dv > 0.0F)) continue;
      const double z = g.fb_px_m / dv;
      const Vec3 ray = R * Vec3((x - g.cx_px) / g.fx_px, (y - g.cy_px) / g.fx_px, 1.0);
      horizontal.at<float>(y, x) = static_cast<float>(z * (ray.x() * ahead.x() + ray.y() * ahead.y()));
      up.at<float>(y, x) = static_cast<float>(camera.z() + z * ray.z());
    }
  }

  for (int y0 = 0; y0 < rows; ++y0) {
    for (int x0 = 0; x0 < cols; ++x0) {
      const float seed = disparity.at<float>(y0, x0);
      if (visited.at<std::uint8_t>(y0, x0) != 0 || !(seed > 0.0F)) continue;
      // Grow the region of distances ahead within the tolerance of the seed's (4-neighbours).
      const float seed_h = horizontal.at<float>(y0, x0);
      const float tol = static_cast<float>(o.region_tolerance) * seed_h;
      Region r;
      r.top = r.bottom = y0;
      std::vector<std::pair<int, int>> pixels;
      stack.clear();
      stack.emplace_back(x0, y0);
      visited.at<std::uint8_t>(y0, x0) = 1;
      while (!stack.empty()) {
        const cv::Point p = stack.back();
        stack.pop_back();
        pixels.emplace_back(p.x, p.y);
        for (const cv::Point d : {cv::Point(1, 0), cv::Point(-1, 0), cv::Point(0, 1), cv::Point(0, -1)}) {
          const cv::Point q = p + d;
          if (q.x < 0 || q.y < 0 || q.x >= cols || q.y >= rows || visited.at<std::uint8_t>(q) != 0) continue;
          const float h = horizontal.at<float>(q);
          if (!(h > 0.0F) || std::abs(h - seed_h) > tol) continue;
          visited.at<std::uint8_t>(q) = 1;
          stack.push_back(q);
        }
      }
      if (seed < min_disparity) continue;
      float low = std::numeric_limits<float>::infinity();
      float high = -std::numeric_limits<float>::infinity();
      for (const auto& [x, y] : pixels) {
        r.top = std::min(r.top, y);
        r.bottom = std::max(r.bottom, y);
        low = std::min(low, up.at<float>(y, x));
        high = std::max(high, up.at<float>(y, x));
      }
      const int height = r.bottom - r.top + 1;
      if (height < o.min_height_px || static_cast<int>(pixels.size()) < o.min_height_px * o.min_width_px) continue;
      ++st.regions;
      if (high - low < o.min_height_m) {  // a band of ground, a stone: not a standing trunk
        ++st.rejected_shape;
        continue;
      }
      r.row_min.assign(static_cast<std::size_t>(height), cols);
      r.row_max.assign(static_cast<std::size_t>(height), -1);
      for (const auto& [x, y] : pixels) {
        const auto i = static_cast<std::size_t>(y - r.top);
        r.row_min[i] = std::min(r.row_min[i], x);
        r.row_max[i] = std::max(r.row_max[i], x);
      }
      std::vector<int> widths;
      for (std::size_t i = 0; i < r.row_min.size(); ++i) {
        if (r.row_max[i] >= r.row_min[i]) widths.push_back(r.row_max[i] - r.row_min[i] + 1);
      }
      std::vector<int> sorted = widths;
      const int width = median_in_place(sorted);
      if (width < o.min_width_px || static_cast<double>(width) / height > o.max_aspect) {
        ++st.rejected_shape;
        continue;
      }
      // The trunk's rows: those not much wider than the median (the ground band at its foot is).
      std::vector<double> centres;
      std::vector<float> ds;
      std::vector<std::uint32_t> ids;
      int mid_row = 0;
      int trunk_rows = 0;
      for (std::size_t i = 0; i < r.row_min.size(); ++i) {
        if (r.row_max[i] < r.row_min[i] || r.row_max[i] - r.row_min[i] + 1 > 2 * width) continue;
        centres.push_back(0.5 * (r.row_min[i] + r.row_max[i]));
        mid_row += r.top + static_cast<int>(i);
        ++trunk_rows;
        const int y = r.top + static_cast<int>(i);
        for (int x = r.row_min[i]; x <= r.row_max[i]; ++x) {
          const float v = disparity.at<float>(y, x);
          const float h = horizontal.at<float>(y, x);
          if (v > 0.0F && std::abs(h - seed_h) <= tol) {
            ds.push_back(v);
            if (with_ids) ids.push_back(static_cast<std::uint32_t>(object_ids->at<std::int32_t>(y, x)));
          }
        }
      }
      if (trunk_rows < o.min_height_px || ds.empty()) {
        ++st.rejected_shape;
        continue;
      }
      const double u = median_in_place(centres);
      const double d = median_in_place(ds);
      const double v = static_cast<double>(mid_row) / trunk_rows;
      const double z = g.fb_px_m / d;
      // Block matching widens a silhouette by about half a block on each side.
      const double w = std::max(1.0, static_cast<double>(width) - o.edge_fattening_px);
      const double diameter = diameter_from_silhouette(w, z, g.fx_px);
      if (!(diameter >= o.min_diameter_m && diameter <= o.max_diameter_m)) {
        ++st.rejected_size;
        continue;
      }
      std::optional<LandmarkObservation> obs =
          observe_behind_surface("tree", u, v, z, 0.5 * diameter, g, T_base_optical,
                                 StereoSigmas{o.disparity_sigma_px, o.column_sigma_px, o.min_sigma_m});
      if (!obs) continue;
      if (!ids.empty()) {
        const std::uint32_t best = most_frequent_id(ids);
        obs->truth_id = best == 0xFFFFFFFFU ? 0 : best;  // the sky is no object
      }
      candidates.push_back({std::move(*obs), ds.size()});
    }
  }
  // One trunk can fall apart into several regions (a branch or a bush in front of it, a band of
  // pixels without an estimate): of candidates closer than merge_distance_m, the one with the
  // most pixels stays.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.pixels > b.pixels; });
  for (Candidate& c : candidates) {
    const bool near_kept = std::any_of(out.landmarks.begin(), out.landmarks.end(), [&](const LandmarkObservation& k) {
      return std::hypot(k.x_m - c.obs.x_m, k.y_m - c.obs.y_m) < o.merge_distance_m;
    });
    if (near_kept) {
      ++st.merged;
      continue;
    }
    out.landmarks.push_back(std::move(c.obs));
    ++st.detections;
  }
  return out;
}

// ---- component ----

StereoTreeDetector::StereoTreeDetector(const ComponentContext& ctx)
    : StereoLandmarkDetector(ctx, "detected trunks in the robot frame (class tree)") {
  bind("region_tolerance", options_.region_tolerance).range(1e-4, 0.99)
      .doc("relative difference of the distance ahead (horizontal) to a region's seed pixel that still joins the "
           "region");
  bind("min_height_px", options_.min_height_px).unit("px").range(2, 100000).doc("shortest trunk region in the image");
  bind("min_height_m", options_.min_height_m).unit("m").range(1e-3, 1e3)
      .doc("least height a trunk region spans in the world (its points' lowest to highest)");
  bind("min_width_px", options_.min_width_px).unit("px").range(1, 100000).doc("narrowest trunk region (median row width)");
  bind("max_aspect", options_.max_aspect).range(1e-3, 100.0).doc("largest median width / height of a trunk region");
  bind("min_diameter_m", options_.min_diameter_m).unit("m").range(1e-3, 100.0).doc("smallest accepted trunk diameter");
  bind("max_diameter_m", options_.max_diameter_m).unit("m").range(1e-3, 100.0).doc("largest accepted trunk diameter");
  bind("max_range_m", options_.max_range_m).unit("m").range(0.1, 1e4).doc("farther regions are ignored");
  bind("edge_fattening_px", options_.edge_fattening_px).unit("px").range(0.0, 100.0)
      .doc("taken off a region's width: block matching widens silhouettes by about a block (the disparity "
           "stage's block_size)");
  bind("merge_distance_m", options_.merge_distance_m).unit("m").range(0.0, 100.0)
      .doc("of trunk candidates closer than this, only the one with the most pixels is kept (0: no merging)");
  bind("disparity_sigma_px", options_.disparity_sigma_px).unit("px").range(1e-4, 100.0)
      .doc("σ of a trunk's median disparity (range covariance)");
  bind("column_sigma_px", options_.column_sigma_px).unit("px").range(1e-4, 100.0)
      .doc("σ of a trunk's centre column (bearing covariance)");
  bind("min_sigma_m", options_.min_sigma_m).unit("m").range(0.0, 10.0).doc("added in quadrature to the position σ");
}

void StereoTreeDetector::configure() { configure_detector(options_); }

LandmarkObservations StereoTreeDetector::detect(const cv::Mat& disparity, const StereoGeometry& geometry,
                                                const Isometry3& T_base_optical, const cv::Mat* object_ids) {
  return detect_stereo_trees(disparity, geometry, T_base_optical, options_, object_ids, &stats_);
}

nlohmann::json StereoTreeDetector::detector_report() const {
  return {{"images", stats_.images},
          {"regions", stats_.regions},
          {"rejected_shape", stats_.rejected_shape},
          {"rejected_size", stats_.rejected_size},
          {"merged", stats_.merged},
          {"detections", stats_.detections}};
}

}  // namespace vtb::perception
