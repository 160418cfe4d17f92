#include "vtb/sensors/sim/tof_camera.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>

#include "vtb/core/error.hpp"
#include "vtb/world/world.hpp"

namespace vtb::sim {

TofCamera::TofCamera(const ComponentContext& ctx) : MountedSensor(ctx, 10.0, 1.2) {}

TofShading TofCamera::shading() const {
  TofShading s;
  s.sun_world = sun_direction(sun_);
  s.shadows = shadows_.value();
  s.ambient = ambient_.value();
  s.emitter_electrons = emitter_.value();
  s.sun_electrons = sun_electrons_.value();
  s.modulation_hz = modulation_.value();
  return s;
}

void TofCamera::configure() {
  MountedSensor::configure();
  declare_frame(optical_frame(name()), name(), CameraSensor::T_sensor_optical());
  if (!(far_.value() > near_.value())) {
    throw InputError(fmt::format("far_m ({}) must be larger than near_m ({})", far_.value(), near_.value()));
  }
  world_ = &require_world();
  const auto width = static_cast<std::uint32_t>(width_.value());
  const double fx = 0.5 * static_cast<double>(width) / std::tan(0.5 * hfov_.value());
  // The renderer's encoding is that of the shaded image it does not make here.
  renderer_.emplace(CameraIntrinsics::centred(width, static_cast<std::uint32_t>(height_.value()), fx), "mono8",
                    near_.value(), far_.value());
}

TofFrame TofCamera::render_from(const Isometry3& T_world_sensor) const {
  return renderer_->render_tof(world_->scene(), T_world_sensor, shading());
}

void TofCamera::tick(TimeNs now) {
  const auto pose = sensor_pose();
  if (!pose) return;
  const auto t0 = std::chrono::steady_clock::now();
  TofFrame frame = render_from(*pose);
  render_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++frames_;
  const std::size_t n = static_cast<std::size_t>(frame.distance.width) * frame.distance.height;
  pixels_ += n;
  for (std::uint32_t v = 0; v < frame.distance.height; ++v) {
    for (std::uint32_t u = 0; u < frame.distance.width; ++u) returns_ += std::isfinite(frame.distance.depth_at(u, v)) ? 1 : 0;
  }
  frame_.publish(now, std::move(frame));
}

nlohmann::json TofCamera::report() const {
  return {{"frames", frames_},
          {"width_px", width_.value()},
          {"height_px", height_.value()},
          {"fx_px", renderer_ ? renderer_->fx_px() : 0.0},
          {"unambiguous_range_m", 299792458.0 / (2.0 * modulation_.value())},
          {"return_fraction", pixels_ > 0 ? static_cast<double>(returns_) / static_cast<double>(pixels_) : 0.0},
          {"render_ms_per_frame", frames_ > 0 ? 1e3 * render_s_ / static_cast<double>(frames_) : 0.0}};
}

}  // namespace vtb::sim
