#include "vtb/experiment/run_trace.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "vtb/board/board.hpp"
#include "vtb/board/types.hpp"
#include "vtb/core/geometry.hpp"
#include "vtb/experiment/metrics.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::experiment {
namespace {

double yaw_of(const std::array<double, 4>& q) {  // (w, x, y, z)
  return std::atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
}

/// True when a sample at t should be kept after one at `last` (thinning).
bool due(double t, double& last, double interval) {
  if (t < last + interval) return false;
  last = t;
  return true;
}

}  // namespace

TraceCollector::TraceCollector(Board& board, TimeNs start_time, TraceOptions options) : options_(options) {
  trace_.start_s = ns_to_seconds(start_time);
  const double interval = options_.min_interval_s;
  RunTrace* trace = &trace_;
  const std::size_t max_detections = options_.max_detections;

  // Truth: the first true pose (rover.truth, or a replayed recording's truth topic).
  OutputBase* truth = nullptr;
  for (Component* c : board.order())
    for (const auto& out : c->outputs())
      if (out->type().cpp_type == typeid(Pose3DWithCovariance) && !truth && out->role() == OutputRole::kGroundTruth)
        truth = out.get();
  if (truth) {
    trace_.truth_topic = truth->topic();
    auto last = std::make_shared<double>(-1e300);
    truth->add_tap([trace, last, interval](const OutputBase&, const AnySample& s) {
      const double t = ns_to_seconds(s.stamp);
      if (!due(t, *last, interval)) return;
      const auto& p = *static_cast<const Pose3DWithCovariance*>(s.payload.get());
      trace->truth.push_back({t, p.position[0], p.position[1], yaw_of(p.orientation)});
    });
  }

  for (Component* c : board.order()) {
    for (const auto& out : c->outputs()) {
      const auto& type = out->type();
      auto last = std::make_shared<double>(-1e300);
      if (type.cpp_type == typeid(GpsFix)) {
        const std::size_t k = trace_.fixes.size();
        trace_.fixes.push_back({out->topic(), c->type(), {}});
        out->add_tap([trace, k, last, interval](const OutputBase&, const AnySample& s) {
          const double t = ns_to_seconds(s.stamp);
          if (!due(t, *last, interval)) return;
          const auto& f = *static_cast<const GpsFix*>(s.payload.get());
          trace->fixes[k].samples.push_back({t, f.position[0], f.position[1], f.has_heading, f.heading_rad,
                                             f.covariance[0], f.covariance[1], f.covariance[4],
                                             static_cast<int>(f.status)});
        });
      } else if (type.cpp_type == typeid(Odometry)) {
        const std::size_t k = trace_.odometry.size();
        trace_.odometry.push_back({out->topic(), c->type(), {}});
        out->add_tap([trace, k, last, interval](const OutputBase&, const AnySample& s) {
          const double t = ns_to_seconds(s.stamp);
          if (!due(t, *last, interval)) return;
          const auto& o = *static_cast<const Odometry*>(s.payload.get());
          trace->odometry[k].samples.push_back({t, o.pose.x, o.pose.y, o.pose.theta});
        });
      } else if (type.cpp_type == typeid(LandmarkObservations)) {
        const std::size_t k = trace_.detections.size();
        trace_.detections.push_back({out->topic(), c->type(), {}});
        const double every = options_.detection_interval_s;
        out->add_tap([trace, k, max_detections, last, every](const OutputBase&, const AnySample& s) {
          auto& series = trace->detections[k].samples;
          const double t = ns_to_seconds(s.stamp);
          if (!due(t, *last, every)) return;
          for (const auto& l : static_cast<const LandmarkObservations*>(s.payload.get())->landmarks) {
            if (series.size() >= max_detections) return;
            if (!std::isfinite(l.x_m) || !std::isfinite(l.y_m)) continue;
            series.push_back({t, l.x_m, l.y_m, l.diameter_m, l.landmark_class});
          }
        });
      } else if (type.name == "vtb.FilterStatistics") {
        const std::size_t k = trace_.statistics.size();
        trace_.statistics.push_back({out->topic(), {}});
        out->add_tap([trace, k, last, interval](const OutputBase&, const AnySample& s) {
          const double t = ns_to_seconds(s.stamp);
          if (!due(t, *last, interval)) return;
          const nlohmann::json j = s.to_json();
          for (const auto& [key, value] : j.items())
            if (value.is_number()) trace->statistics[k].fields[key].emplace_back(t, value.get<double>());
        });
      }
    }
  }
}

}  // namespace vtb::experiment
