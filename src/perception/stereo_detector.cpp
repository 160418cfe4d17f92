#include "vtb/perception/stereo_detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "vtb/sensors/image_mat.hpp"

namespace vtb::perception {

void StereoGeometry::validate() const {
  if (!(fx_px > 0.0) || !(fb_px_m > 0.0) || !std::isfinite(fb_px_m) || !std::isfinite(fx_px)) {
    throw InputError(fmt::format("stereo geometry needs f > 0 and f B > 0 (got f {}, f B {})", fx_px, fb_px_m));
  }
}

std::optional<LandmarkObservation> observe_behind_surface(const std::string& landmark_class, double u_px, double v_px,
                                                          double z_m, double radius_m, const StereoGeometry& g,
                                                          const Isometry3& T_base_optical, const StereoSigmas& sigmas) {
  const Vec3 surface_optical((u_px - g.cx_px) / g.fx_px * z_m, (v_px - g.cy_px) / g.fx_px * z_m, z_m);
  const Vec3 surface = T_base_optical * surface_optical;
  const Vec3 camera = T_base_optical.translation();
  Vec2 dir(surface.x() - camera.x(), surface.y() - camera.y());
  if (!(dir.norm() >= 1e-9)) return std::nullopt;
  dir.normalize();
  const Vec2 centre = Vec2(surface.x(), surface.y()) + radius_m * dir;
  const double range = centre.norm();
  const double bearing = std::atan2(centre.y(), centre.x());
  const double sigma_range = std::hypot(z_m * z_m * sigmas.disparity_px / g.fb_px_m, sigmas.min_m);
  const double sigma_bearing = std::hypot(sigmas.column_px / g.fx_px, sigmas.min_m / std::max(range, 1e-3));
  LandmarkObservation obs =
      LandmarkObservation::from_range_bearing(landmark_class, range, bearing, sigma_range, sigma_bearing);
  obs.diameter_m = 2.0 * radius_m;
  const bool finite = std::isfinite(obs.x_m) && std::isfinite(obs.y_m) && std::isfinite(obs.diameter_m) &&
                      std::all_of(obs.covariance.begin(), obs.covariance.end(), [](double c) { return std::isfinite(c); });
  if (!finite) return std::nullopt;
  return obs;
}

double diameter_from_silhouette(double width_px, double z_m, double fx_px) {
  return 2.0 * width_px * z_m / std::max(2.0 * fx_px - width_px, 1.0);
}

void draw_stereo_detections(cv::Mat& bgr, const std::vector<LandmarkObservation>& landmarks,
                            const std::vector<cv::RotatedRect>& outlines, const StereoGeometry& g,
                            const Isometry3& T_base_optical) {
  const int thickness = std::max(2, bgr.cols / 320);
  const double font = 0.2 * thickness;
  const Isometry3 T_optical_base = T_base_optical.inverse();
  for (std::size_t i = 0; i < landmarks.size(); ++i) {
    const LandmarkObservation& l = landmarks[i];
    cv::Point label;
    if (i < outlines.size()) {
      cv::ellipse(bgr, outlines[i], cv::Scalar(0, 140, 255), thickness, cv::LINE_AA);
      label = cv::Point(static_cast<int>(outlines[i].center.x), static_cast<int>(outlines[i].center.y));
    } else {
      const Vec3 p = T_optical_base * Vec3(l.x_m, l.y_m, 0.0);
      if (!(p.z() > 0.0) || !std::isfinite(p.x())) continue;
      const double u = g.cx_px + g.fx_px * p.x() / p.z();
      const double half = 0.5 * g.fx_px * l.diameter_m / p.z();
      cv::rectangle(bgr, cv::Point(static_cast<int>(u - half), 0), cv::Point(static_cast<int>(u + half), bgr.rows - 1),
                    cv::Scalar(60, 220, 60), thickness, cv::LINE_AA);
      label = cv::Point(static_cast<int>(u), bgr.rows / 2);
    }
    cv::putText(bgr, fmt::format("{:.2f} m", l.diameter_m), label, cv::FONT_HERSHEY_SIMPLEX, font,
                cv::Scalar(0, 220, 255), std::max(1, thickness / 2), cv::LINE_AA);
  }
}

StereoLandmarkDetector::StereoLandmarkDetector(const ComponentContext& ctx, const std::string& landmarks_doc)
    : Component(ctx),
      disparity_(input<Image>("disparity", InputKind::kTrigger, "rectified disparity, 32FC1 in px (NaN: none)")),
      depth_(input<Image>("depth", InputKind::kPassive, "depth of the same stamp, 32FC1 in m (gives f x baseline)")),
      valid_(input<Image>("valid", InputKind::kPassive,
                          "optional: mono8 mask of the same stamp, 0 where the disparity was filled, not matched")),
      object_id_(input<Image>("object_id", InputKind::kPassive, "optional truth: object ids (32SC1) of the same stamp")),
      landmarks_(output<LandmarkObservations>("landmarks", landmarks_doc, std::string(kBaseLinkFrame))) {}

void StereoLandmarkDetector::react(TimeNs) {
  disparity_.consume([&](const Sample<Image>& s) {
    const Image& d = s.value();
    const auto depth = depth_.peek_latest();
    if (!depth || depth->stamp != s.stamp) {
      ++without_depth_;
      return;
    }
    cv::Mat dm = image_view(d, "32FC1");
    if (const auto valid = valid_.peek_latest(); valid && valid->stamp == s.stamp) {
      const cv::Mat vm = image_view(valid->value(), "mono8");
      if (vm.size() == dm.size()) {
        dm = dm.clone();
        dm.setTo(std::numeric_limits<float>::quiet_NaN(), vm == 0);  // filled pixels are no measurement
      }
    }
    const cv::Mat zm = image_view(depth->value(), "32FC1");
    if (zm.size() != dm.size()) {
      throw InputError(fmt::format("{}: the depth image is {}x{} but the disparity {}x{}", name(), zm.cols, zm.rows,
                                   dm.cols, dm.rows));
    }
    // f B from any pixel with both: z d = f B everywhere (the same for every pixel).
    double fb = 0.0;
    for (int y = 0; y < dm.rows && fb == 0.0; y += 4) {
      for (int x = 0; x < dm.cols; x += 4) {
        const float dv = dm.at<float>(y, x);
        const float zv = zm.at<float>(y, x);
        if (dv > 0.0F && std::isfinite(zv)) {
          fb = static_cast<double>(dv) * zv;
          break;
        }
      }
    }
    LandmarkObservations found;
    outlines_.clear();
    if (fb > 0.0) {
      const StereoGeometry g{d.fx_px, d.cx_px, d.cy_px, fb};
      const Isometry3 T_base_optical = frames().lookup(kBaseLinkFrame, optical_frame(s.frame.name()));
      std::optional<cv::Mat> ids;
      if (const auto id = object_id_.peek_latest(); id && id->stamp == s.stamp && id->value().encoding == "32SC1") {
        ids = image_view(id->value(), "32SC1");
      }
      found = detect(dm, g, T_base_optical, ids ? &*ids : nullptr);
    }
    landmarks_.publish(s.stamp, std::move(found));
  });
}

nlohmann::json StereoLandmarkDetector::report() const {
  nlohmann::json r = detector_report();
  r["disparities_without_depth"] = without_depth_;
  return r;
}

}  // namespace vtb::perception
