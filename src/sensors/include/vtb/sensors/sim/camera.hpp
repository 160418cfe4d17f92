#pragma once
// sim.camera: an ideal pinhole camera on the rover. One ray per pixel through the world's Embree
// scene (rows cast as coherent ray streams, row blocks on oneTBB workers; every pixel depends
// only on its own ray, so the bytes do not depend on the thread count), shaded as a Lambertian
// surface under a sun and a uniform sky:
//
//   albedo_c = material albedo (world) x tint of the hit's class (ground, rock, tree, clutter)
//   E        = max(0, n . s) x lit + ambient          (lit = 0 in a cast shadow, shadows on)
//   v_c      = exposure x albedo_c x E                  (linear display value)
//   v_c      = f v_c + (1 - f) sky_c,  f = exp(-haze_per_m x range)   (distance haze)
//   pixel_c  = round(255 x clamp(v_c, 0, 1)^(1 / gamma))
//
// A ray that hits nothing within far_m shows the sky colour: pixel_c = round(255 x sky_rgb_c).
// mono8 uses the luminance 0.2126 R + 0.7152 G + 0.0722 B of the linear v. The optional depth
// image (32FC1) holds the depth along the optical axis in metres (NaN: no hit within far_m).
// The sun direction comes from sun_azimuth_rad / sun_elevation_rad with the conventions of
// sim.sun_sensor (set both to the same values to agree).
//
// Frames: the images are published in the camera's frame (its name, mounted on base_link); their
// pixel axes are the optical frame "<name>_optical" (x right, y down, z forward), which the camera
// declares as a child of its frame at T_sensor_optical().

#include <array>
#include <optional>
#include <vector>

#include "vtb/sensors/sim/mounted.hpp"
#include "vtb/sensors/types.hpp"
#include "vtb/world/scene.hpp"

namespace vtb::sim {

struct Tracing;

/// The pinhole geometry of a rendered camera: image size, intrinsics [px] and radial-tangential
/// ("plumb_bob") distortion k1, k2, p1, p2, k3 of OpenCV's model (all zero: an ideal pinhole).
/// A pixel (u, v) sees the ray whose distorted normalized coordinates are ((u - cx) / fx,
/// (v - cy) / fy), so a distorted image is rendered directly, ray by ray.
struct CameraIntrinsics {
  std::uint32_t width = 640;
  std::uint32_t height = 480;
  double fx_px = 554.3;
  double fy_px = 554.3;
  double cx_px = 319.5;
  double cy_px = 239.5;
  std::array<double, 5> distortion{};

  /// Square pixels, principal point at the image centre ((width - 1) / 2, (height - 1) / 2).
  [[nodiscard]] static CameraIntrinsics centred(std::uint32_t width, std::uint32_t height, double fx_px);
  [[nodiscard]] bool distorted() const;
  /// The distorted normalized coordinates of an ideal (undistorted) normalized point.
  [[nodiscard]] std::array<double, 2> distort(double x, double y) const;
  /// The ideal normalized point whose distortion is (xd, yd) (fixed-point iteration; exact to
  /// ~1e-12 for the distortions of real lenses).
  [[nodiscard]] std::array<double, 2> undistort(double xd, double yd) const;
  /// Throws InputError for a zero size, a non-positive focal length or non-finite values.
  void validate() const;
  /// True when undistort inverts distort at the image corners (to 1e-6): the distortion does not
  /// fold the image over, as no lens does.
  [[nodiscard]] bool one_to_one() const;
};

/// The procedural albedo texture of rendered surfaces: the material albedo times
/// clamp(1 + contrast x n(p), 0.05, 2), with n in [-1, 1] three octaves of 3D value noise of the
/// world point p (wavelength, half, quarter), a pure function of the seed: the same surface looks
/// the same from every camera, which is what stereo matching needs.
struct SurfaceTexture {
  double contrast = 0.0;       ///< 0: plain material albedo
  double wavelength_m = 0.4;   ///< wavelength of the coarsest octave
  std::uint64_t seed = 0;
  /// The factor on the albedo at world point p.
  [[nodiscard]] double factor(const Vec3& p) const;
};

/// How a frame is rendered (from the component's parameters; plain values, for tests and benches).
struct CameraShading {
  Vec3 sun_world = Vec3(0.0, 0.0, 1.0);  ///< unit vector towards the sun, world frame
  bool shadows = true;                    ///< cast a shadow ray per lit pixel
  double ambient = 0.2;                   ///< sky light on every surface (irradiance units of the sun)
  double exposure = 2.0;                  ///< linear gain
  double gamma = 2.2;                     ///< display gamma (1 = linear)
  double haze_per_m = 0.0;                ///< extinction coefficient [1/m]; 0 = no haze
  std::array<double, 3> sky_rgb{0.82, 0.66, 0.50};  ///< display colour of the sky, 0..1
  /// Per-class tint of the material albedo, indexed by HitClass (ground, rock, tree, clutter, other).
  std::array<std::array<double, 3>, 6> tint_rgb{};
  SurfaceTexture texture;
};

/// How a time-of-flight frame is made (sim.tof_camera's parameters; plain values). The camera's
/// emitter sits at its centre and lights the scene uniformly over the field of view; a surface of
/// albedo rho (material albedo x texture) at range r, lit at incidence theta, returns
///   amplitude = emitter_electrons x rho x cos(theta) / r^2
///   intensity = amplitude + sun_electrons x rho x (direct + ambient)
/// with direct the sun's cosine on the surface (0 in a cast shadow). Misses: distance NaN,
/// amplitude and intensity 0.
struct TofShading {
  Vec3 sun_world = Vec3(0.0, 0.0, 1.0);  ///< unit vector towards the sun, world frame
  bool shadows = true;
  double ambient = 0.2;               ///< sky light, relative to the sun
  double emitter_electrons = 5e4;     ///< amplitude of a white Lambertian surface at 1 m, facing the camera
  double sun_electrons = 5e3;         ///< background of full sun on a white Lambertian surface facing it
  double modulation_hz = 20e6;
  SurfaceTexture texture;
};

/// The pinhole geometry and the renderer (reusable without a board).
class CameraRenderer {
 public:
  /// Square pixels, principal point at the image centre ((width - 1) / 2, (height - 1) / 2).
  CameraRenderer(std::uint32_t width, std::uint32_t height, double fx_px, std::string encoding, double near_m,
                 double far_m);
  /// Any intrinsics, with distortion (throws InputError for invalid ones).
  CameraRenderer(const CameraIntrinsics& intrinsics, std::string encoding, double near_m, double far_m);

  struct Frame {
    Image image;
    std::optional<Image> depth;      ///< 32FC1, when asked for
    std::optional<Image> object_id;  ///< 32SC1 holding the hit's catalogue id as uint32 (kTerrainId
                                     ///< for the ground, kNoObjectId for the sky), when asked for
    std::uint64_t hits = 0;          ///< pixels that hit something
  };
  /// What a frame holds besides the image.
  struct Parts {
    bool depth = false;
    bool object_id = false;
  };
  /// One frame from T_world_sensor (sensor frame: x forward, y left, z up).
  [[nodiscard]] Frame render(const world::Scene& scene, const Isometry3& T_world_sensor, const CameraShading& shading,
                             bool with_depth) const;
  [[nodiscard]] Frame render(const world::Scene& scene, const Isometry3& T_world_sensor, const CameraShading& shading,
                             Parts parts) const;
  /// One time-of-flight frame from T_world_sensor: the same rays, radiometry of TofShading.
  [[nodiscard]] TofFrame render_tof(const world::Scene& scene, const Isometry3& T_world_sensor,
                                    const TofShading& shading) const;

  /// Unit ray direction of pixel (u, v) in the sensor frame.
  [[nodiscard]] Vec3 direction_sensor(std::uint32_t u, std::uint32_t v) const;
  [[nodiscard]] double fx_px() const { return intrinsics_.fx_px; }
  [[nodiscard]] const CameraIntrinsics& intrinsics() const { return intrinsics_; }

  static constexpr std::uint32_t rows_per_task = 8;

 private:
  /// A zero image of this camera's size and encoding, carrying its intrinsics and distortion.
  [[nodiscard]] Image blank(const char* encoding) const;
  /// What the rays of one frame share (the pose, the sun, near and far).
  [[nodiscard]] Tracing trace_setup(const world::Scene& scene, const Isometry3& T_world_sensor, const Vec3& sun,
                                    bool shadows) const;
  CameraIntrinsics intrinsics_;
  std::uint32_t width_;
  std::uint32_t height_;
  std::string encoding_;
  double near_m_;
  double far_m_;
  std::vector<float> dir_;  ///< per pixel: unit direction in the sensor frame (x, y, z)
  std::vector<float> cos_axis_;  ///< per pixel: cosine between its ray and the optical axis
};

/// The parameters, renderer and shading shared by the simulated cameras (sim.camera,
/// sim.stereo_camera): image geometry, encoding, near/far, sun, sky, exposure and tints, the
/// truth images asked for, and the surface texture.
class CameraSensor : public MountedSensor {
 public:
  void configure() override;
  [[nodiscard]] CameraShading shading() const;
  /// T_sensor_optical: the optical frame (x right, y down, z forward) in the sensor frame.
  [[nodiscard]] static Isometry3 T_sensor_optical();

 protected:
  /// The defaults that differ between the kinds of camera.
  struct Defaults {
    const char* encoding = "rgb8";
    bool depth = false;
    bool object_ids = false;
    double texture_contrast = 0.0;
  };
  CameraSensor(const ComponentContext& ctx, const Defaults& defaults);
  /// The intrinsics from the parameters (a derived camera adds its distortion).
  [[nodiscard]] virtual CameraIntrinsics intrinsics() const;
  [[nodiscard]] CameraRenderer::Parts parts() const { return {depth_on_.value(), object_ids_on_.value()}; }
  [[nodiscard]] const CameraRenderer& renderer() const { return *renderer_; }
  [[nodiscard]] const world::World& scene_world() const { return *world_; }

  Param<std::int64_t>& width_ = param<std::int64_t>("width_px", 640).range(1, 8192).doc("image width");
  Param<std::int64_t>& height_ = param<std::int64_t>("height_px", 480).range(1, 8192).doc("image height");
  Param<double>& hfov_ = param<double>("hfov_rad", 1.0471975511965976).unit("rad").range(0.01, 3.1)
                             .doc("horizontal field of view (used when fx_px is 0)");
  Param<double>& fx_ = param<double>("fx_px", 0.0).unit("px").range(0.0, 1e6)
                           .doc("focal length in pixels (square pixels); 0: from hfov_rad");
  Param<std::string>& encoding_;
  Param<double>& near_ = param<double>("near_m", 0.05).unit("m").range(0.0, 1e5).doc("nearer surfaces are not seen");
  Param<double>& far_ = param<double>("far_m", 500.0).unit("m").range(1e-3, 1e6).doc("farther than this is sky");
  Param<bool>& depth_on_;
  SunParams sun_ = declare_sun();
  Param<bool>& shadows_ = param<bool>("shadows", true).doc("cast shadows (one more ray per sunlit pixel)");
  Param<double>& ambient_ = param<double>("ambient", 0.2).range(0.0, 10.0).doc("sky light on every surface, relative to the sun");
  Param<double>& exposure_ = param<double>("exposure", 2.0).range(0.0, 1e3).doc("linear gain before the gamma");
  Param<double>& gamma_ = param<double>("gamma", 2.2).range(0.1, 10.0).doc("display gamma (1: linear pixels)");
  Param<double>& haze_ = param<double>("haze_per_m", 0.0).unit("1/m").range(0.0, 10.0)
                             .doc("distance haze: extinction coefficient towards the sky colour (0: none)");
  Param<std::vector<double>>& sky_ = param<std::vector<double>>("sky_rgb", {0.82, 0.66, 0.50})
                                         .doc("sky colour (display values 0..1, red green blue)");
  Param<std::vector<double>>& tint_ground_ = param<std::vector<double>>("tint_ground_rgb", {1.3, 0.95, 0.7})
                                                 .doc("ground (terrain, craters, hills): factors on the material albedo");
  Param<std::vector<double>>& tint_rock_ = param<std::vector<double>>("tint_rock_rgb", {1.1, 0.95, 0.85})
                                               .doc("rocks: factors on the material albedo");
  Param<std::vector<double>>& tint_tree_ = param<std::vector<double>>("tint_tree_rgb", {0.9, 0.7, 0.5})
                                               .doc("tree trunks: factors on the material albedo");
  Param<std::vector<double>>& tint_clutter_ = param<std::vector<double>>("tint_clutter_rgb", {0.6, 1.0, 0.5})
                                                  .doc("clutter (undergrowth): factors on the material albedo");
  /// The texture's seed: the scenario's, so that every camera of a scenario sees one texture.
  std::uint64_t texture_seed_;
  Param<bool>& object_ids_on_;
  Param<double>& texture_contrast_;
  Param<double>& texture_wavelength_ = param<double>("texture_wavelength_m", 0.4).unit("m").range(1e-3, 1e3)
                                           .doc("surface texture: wavelength of its coarsest octave");

 private:
  std::optional<CameraRenderer> renderer_;
  const world::World* world_ = nullptr;
};

class Camera final : public CameraSensor {
 public:
  explicit Camera(const ComponentContext& ctx);
  void tick(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;
  void configure() override;

  /// One frame from an explicit sensor pose (tests, benchmarks).
  [[nodiscard]] CameraRenderer::Frame render_from(const Isometry3& T_world_sensor) const;

 private:
  Output<Image>& image_ = output<Image>("image", "the camera image (mono8 or rgb8)");
  Output<Image>& depth_ = output<Image>("depth", "depth along the optical axis, 32FC1 in m (when depth is on)");
  Output<Image>& object_id_ = output<Image>("object_id", "object id per pixel, 32SC1 (when object_ids is on)");
  std::uint64_t frames_ = 0;
  std::uint64_t pixels_ = 0;
  std::uint64_t hits_ = 0;
  double render_s_ = 0.0;
};

}  // namespace vtb::sim
