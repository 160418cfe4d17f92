#include "vtb/sensors/sim/stereo_camera.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>

#include "vtb/core/error.hpp"
#include "vtb/world/world.hpp"

namespace vtb::sim {

StereoCamera::StereoCamera(const ComponentContext& ctx)
    // A navigation camera: grey, textured surfaces, the truth images for scoring on.
    : CameraSensor(ctx, Defaults{"mono8", true, true, 0.5}),
      right_(output<Image>("right", "the right image, same instant, in frame <name>_right", ctx.name + "_right")) {}

CameraIntrinsics StereoCamera::intrinsics() const {
  CameraIntrinsics c = CameraSensor::intrinsics();
  if (fy_.value() > 0.0) c.fy_px = fy_.value();
  c.distortion = {k1_.value(), k2_.value(), p1_.value(), p2_.value(), k3_.value()};
  return c;
}

Isometry3 StereoCamera::T_left_right() const {
  Isometry3 T = Isometry3::Identity();
  T.translation() = Vec3(0.0, -baseline_.value(), 0.0);
  return T;
}

void StereoCamera::configure() {
  CameraSensor::configure();
  if (!intrinsics().one_to_one()) {
    throw InputError(fmt::format("the distortion (k1 {}, k2 {}, p1 {}, p2 {}, k3 {}) folds the image over at its "
                                 "corners: no lens maps rays so",
                                 k1_.value(), k2_.value(), p1_.value(), p2_.value(), k3_.value()),
                     std::nullopt, "use smaller distortion coefficients");
  }
  declare_frame(right_frame(), name(), T_left_right());
  declare_frame(optical_frame(right_frame()), right_frame(), T_sensor_optical());
}

StereoCamera::Pair StereoCamera::render_from(const Isometry3& T_world_left) const {
  const CameraShading s = shading();
  const world::Scene& scene = scene_world().scene();
  Pair p;
  p.left = renderer().render(scene, T_world_left, s, parts());
  p.right = renderer().render(scene, T_world_left * T_left_right(), s, CameraRenderer::Parts{});
  return p;
}

void StereoCamera::tick(TimeNs now) {
  const auto pose = sensor_pose();
  if (!pose) return;
  const auto t0 = std::chrono::steady_clock::now();
  Pair p = render_from(*pose);
  render_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++pairs_;
  left_.publish(now, std::move(p.left.image));
  right_.publish(now, std::move(p.right.image));
  if (p.left.depth) depth_.publish(now, std::move(*p.left.depth));
  if (p.left.object_id) object_id_.publish(now, std::move(*p.left.object_id));
}

nlohmann::json StereoCamera::report() const {
  return {{"pairs", pairs_},
          {"width_px", width_.value()},
          {"height_px", height_.value()},
          {"fx_px", renderer().fx_px()},
          {"baseline_m", baseline_.value()},
          {"render_ms_per_pair", pairs_ > 0 ? 1e3 * render_s_ / static_cast<double>(pairs_) : 0.0}};
}

}  // namespace vtb::sim
