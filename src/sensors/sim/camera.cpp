#include "vtb/sensors/sim/camera.hpp"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "vtb/core/error.hpp"
#include "vtb/core/random.hpp"
#include "vtb/sensors/sim/laser.hpp"
#include "vtb/world/world.hpp"

namespace vtb::sim {

namespace {

// Linear value -> 8-bit display value round(255 clamp(v, 0, 1)^(1 / gamma)), without a pow per
// pixel: byte b is the number of thresholds ((k + 0.5) / 255)^gamma, k = 0..254, at or below v.
class ByteEncoder {
 public:
  explicit ByteEncoder(double gamma) {
    for (std::size_t k = 0; k < threshold_.size(); ++k) {
      threshold_[k] = std::pow((static_cast<double>(k) + 0.5) / 255.0, gamma);
    }
    for (std::size_t i = 0; i < start_.size(); ++i) start_[i] = search(static_cast<double>(i) / kBins);
  }
  /// The byte: a table gives the byte at the start of v's bin, the thresholds the rest (exactly
  /// the binary search's answer, mostly without a step).
  [[nodiscard]] std::uint8_t operator()(double v) const {
    if (!(v > 0.0)) return 0;
    if (v >= 1.0) return 255;
    std::size_t b = start_[static_cast<std::size_t>(v * kBins)];
    while (b < threshold_.size() && v >= threshold_[b]) ++b;
    return static_cast<std::uint8_t>(b);
  }

 private:
  static constexpr double kBins = 4096.0;
  [[nodiscard]] std::uint8_t search(double v) const {
    return static_cast<std::uint8_t>(std::upper_bound(threshold_.begin(), threshold_.end(), v) - threshold_.begin());
  }
  std::array<double, 255> threshold_{};
  std::array<std::uint8_t, 4097> start_{};
};

struct Scratch {
  std::vector<std::uint32_t> pix;
  std::vector<RTCRayHit> rayhits;
  std::vector<world::Hit> hits;
  std::vector<double> direct;
  std::vector<RTCRay> shadow;
  std::vector<std::uint32_t> shadow_of;
};

double luminance(const std::array<double, 3>& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; }

RTCRay make_ray(const Vec3& origin, const Vec3& direction, float tnear, float tfar) {
  RTCRay r{};
  r.org_x = static_cast<float>(origin.x());
  r.org_y = static_cast<float>(origin.y());
  r.org_z = static_cast<float>(origin.z());
  r.tnear = tnear;
  r.dir_x = static_cast<float>(direction.x());
  r.dir_y = static_cast<float>(direction.y());
  r.dir_z = static_cast<float>(direction.z());
  r.time = 0.0F;
  r.tfar = tfar;
  r.mask = 0xFFFFFFFFU;
  r.id = 0;
  r.flags = 0;
  return r;
}

std::array<double, 3> rgb_param(const std::vector<double>& v, std::string_view name, double max) {
  if (v.size() != 3) throw InputError(fmt::format("{} needs 3 numbers (red, green, blue), got {}", name, v.size()));
  for (double x : v) {
    if (!(x >= 0.0 && x <= max)) throw InputError(fmt::format("{} values must lie in [0, {}] (got {})", name, max, x));
  }
  return {v[0], v[1], v[2]};
}

}  // namespace

CameraIntrinsics CameraIntrinsics::centred(std::uint32_t width, std::uint32_t height, double fx_px) {
  CameraIntrinsics c;
  c.width = width;
  c.height = height;
  c.fx_px = c.fy_px = fx_px;
  c.cx_px = 0.5 * (static_cast<double>(width) - 1.0);
  c.cy_px = 0.5 * (static_cast<double>(height) - 1.0);
  return c;
}

bool CameraIntrinsics::distorted() const {
  return std::any_of(distortion.begin(), distortion.end(), [](double k) { return k != 0.0; });
}

std::array<double, 2> CameraIntrinsics::distort(double x, double y) const {
  const auto [k1, k2, p1, p2, k3] = distortion;
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

std::array<double, 2> CameraIntrinsics::undistort(double xd, double yd) const {
  double x = xd;
  double y = yd;
  for (int i = 0; i < 50; ++i) {
    const auto [dx, dy] = distort(x, y);
    const double ex = dx - xd;
    const double ey = dy - yd;
    x -= ex;
    y -= ey;
    if (std::abs(ex) + std::abs(ey) < 1e-14) break;
  }
  return {x, y};
}

void CameraIntrinsics::validate() const {
  if (width == 0 || height == 0 || !(fx_px > 0.0) || !(fy_px > 0.0)) {
    throw InputError("a camera needs a positive size and focal length");
  }
  if (!std::isfinite(fx_px) || !std::isfinite(fy_px) || !std::isfinite(cx_px) || !std::isfinite(cy_px)) {
    throw InputError("a camera's intrinsics must be finite");
  }
  for (double k : distortion) {
    if (!std::isfinite(k)) throw InputError("a camera's distortion coefficients must be finite");
  }
}

bool CameraIntrinsics::one_to_one() const {
  for (const double u : {0.0, width - 1.0}) {
    for (const double v : {0.0, height - 1.0}) {
      const double xd = (u - cx_px) / fx_px;
      const double yd = (v - cy_px) / fy_px;
      const auto ideal = undistort(xd, yd);
      const auto back = distort(ideal[0], ideal[1]);
      if (!(std::abs(back[0] - xd) < 1e-6 && std::abs(back[1] - yd) < 1e-6)) return false;
    }
  }
  return true;
}

namespace {

// Value noise on the integer lattice: a hash of (cell, seed) in [-1, 1], interpolated by a
// smoothstep in each of the three axes.
double lattice(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  std::uint64_t h = seed ^ (static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ULL) ^
                    (static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4FULL) ^
                    (static_cast<std::uint64_t>(z) * 0x165667B19E3779F9ULL);
  h = (h ^ (h >> 29U)) * 0xBF58476D1CE4E5B9ULL;
  h ^= h >> 32U;
  return static_cast<double>(h >> 11U) * (2.0 / 9007199254740992.0) - 1.0;
}

double value_noise(double x, double y, double z, std::uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy), iz = static_cast<std::int64_t>(fz);
  auto smooth = [](double t) { return t * t * (3.0 - 2.0 * t); };
  const double tx = smooth(x - fx), ty = smooth(y - fy), tz = smooth(z - fz);
  auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  double plane[2];
  for (int dz = 0; dz < 2; ++dz) {
    const double a = lerp(lattice(ix, iy, iz + dz, seed), lattice(ix + 1, iy, iz + dz, seed), tx);
    const double b = lerp(lattice(ix, iy + 1, iz + dz, seed), lattice(ix + 1, iy + 1, iz + dz, seed), tx);
    plane[dz] = lerp(a, b, ty);
  }
  return lerp(plane[0], plane[1], tz);
}

}  // namespace

double SurfaceTexture::factor(const Vec3& p) const {
  if (contrast == 0.0) return 1.0;
  double n = 0.0;
  double amplitude = 0.5;
  double frequency = 1.0 / wavelength_m;
  for (std::uint64_t octave = 0; octave < 3; ++octave) {
    n += amplitude * value_noise(p.x() * frequency, p.y() * frequency, p.z() * frequency, seed + octave);
    amplitude *= 0.5;
    frequency *= 2.0;
  }
  n /= 0.875;  // the amplitudes' sum: n in [-1, 1]
  return std::clamp(1.0 + contrast * n, 0.05, 2.0);
}

CameraRenderer::CameraRenderer(std::uint32_t width, std::uint32_t height, double fx_px, std::string encoding,
                               double near_m, double far_m)
    : CameraRenderer(CameraIntrinsics::centred(width, height, fx_px), std::move(encoding), near_m, far_m) {}

CameraRenderer::CameraRenderer(const CameraIntrinsics& intrinsics, std::string encoding, double near_m, double far_m)
    : intrinsics_(intrinsics),
      width_(intrinsics.width),
      height_(intrinsics.height),
      encoding_(std::move(encoding)),
      near_m_(near_m),
      far_m_(far_m) {
  intrinsics_.validate();
  if (encoding_ != "mono8" && encoding_ != "rgb8") {
    throw InputError(fmt::format("camera encoding '{}' is not mono8 or rgb8", encoding_));
  }
  const std::size_t n = static_cast<std::size_t>(width_) * height_;
  dir_.resize(3 * n);
  cos_axis_.resize(n);
  const CameraIntrinsics& c = intrinsics_;
  const bool distorted = c.distorted();
  for (std::uint32_t v = 0; v < height_; ++v) {
    for (std::uint32_t u = 0; u < width_; ++u) {
      // Optical frame (x right, y down, z forward) -> sensor frame (x forward, y left, z up).
      double xo = (static_cast<double>(u) - c.cx_px) / c.fx_px;
      double yo = (static_cast<double>(v) - c.cy_px) / c.fy_px;
      if (distorted) {
        const auto ideal = c.undistort(xo, yo);
        xo = ideal[0];
        yo = ideal[1];
      }
      const double norm = std::sqrt(xo * xo + yo * yo + 1.0);
      const std::size_t i = static_cast<std::size_t>(v) * width_ + u;
      dir_[3 * i + 0] = static_cast<float>(1.0 / norm);
      dir_[3 * i + 1] = static_cast<float>(-xo / norm);
      dir_[3 * i + 2] = static_cast<float>(-yo / norm);
      cos_axis_[i] = static_cast<float>(1.0 / norm);
    }
  }
}

Vec3 CameraRenderer::direction_sensor(std::uint32_t u, std::uint32_t v) const {
  const std::size_t i = static_cast<std::size_t>(v) * width_ + u;
  return Vec3(dir_[3 * i], dir_[3 * i + 1], dir_[3 * i + 2]);
}

CameraRenderer::Frame CameraRenderer::render(const world::Scene& scene, const Isometry3& T_world_sensor,
                                             const CameraShading& shading, bool with_depth) const {
  return render(scene, T_world_sensor, shading, Parts{with_depth, false});
}

/// What every pixel's ray shares: the scene, the pose and the sun.
struct Tracing {
  const world::Scene& scene;
  Mat3 R;          ///< sensor -> world
  Vec3 origin;     ///< world
  Vec3 sun;        ///< unit, world
  bool shadows;
  float tnear;
  float tfar;
  std::uint32_t width;
  const std::vector<float>& dir;  ///< per pixel: unit direction in the sensor frame
};

namespace {

/// Traces the rows [v0, v1) of an image and hands each pixel to `shade(i, hit, direct)`: i the
/// pixel's index (v * width + u), hit its surface (null: nothing within [near, far]), direct the
/// cosine of the sun on the surface (0 when the sun is behind it or, with shadows, blocked).
/// Rays go in 8 x 8 tiles, Morton order inside a tile: consecutive rays (Embree's packets) are
/// neighbours in both directions, which makes the coherent stream faster than row order. Scratch
/// buffers are kept per thread (fresh megabyte buffers per task cost page faults); every entry
/// that is read is written first, so nothing carries over between tasks. Returns the hits.
template <class Shade>
std::uint64_t trace_rows(const Tracing& t, std::uint32_t v0, std::uint32_t v1, Shade&& shade) {
  thread_local Scratch scratch;
  std::vector<std::uint32_t>& pix = scratch.pix;
  pix.clear();
  for (std::uint32_t u0 = 0; u0 < t.width; u0 += 8) {
    for (std::uint32_t m = 0; m < 64; ++m) {
      const std::uint32_t du = (m & 1U) | ((m >> 1U) & 2U) | ((m >> 2U) & 4U);
      const std::uint32_t dv = ((m >> 1U) & 1U) | ((m >> 2U) & 2U) | ((m >> 3U) & 4U);
      if (u0 + du < t.width && v0 + dv < v1) pix.push_back((v0 + dv) * t.width + u0 + du);
    }
  }
  const std::size_t n = pix.size();
  std::vector<RTCRayHit>& rayhits = scratch.rayhits;
  rayhits.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = pix[k];
    const Vec3 d = t.R * Vec3(t.dir[3 * i], t.dir[3 * i + 1], t.dir[3 * i + 2]);
    rayhits[k].ray = make_ray(t.origin, d, t.tnear, t.tfar);
    rayhits[k].hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rayhits[k].hit.primID = RTC_INVALID_GEOMETRY_ID;
    rayhits[k].hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  }
  RTCScene raw = t.scene.raw();
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect1M(raw, &context, rayhits.data(), static_cast<unsigned>(n), sizeof(RTCRayHit));

  // Direct light needs the sun above the surface; shadow rays for those pixels.
  std::vector<world::Hit>& hits = scratch.hits;
  hits.resize(n);
  std::vector<double>& direct = scratch.direct;
  direct.assign(n, 0.0);
  std::vector<RTCRay>& shadow = scratch.shadow;
  shadow.clear();
  std::vector<std::uint32_t>& shadow_of = scratch.shadow_of;
  shadow_of.clear();
  std::uint64_t hit_count = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (rayhits[k].hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
    ++hit_count;
    t.scene.resolve(rayhits[k], hits[k]);
    const double cos_sun = hits[k].normal.dot(t.sun);
    if (cos_sun <= 0.0) continue;
    direct[k] = cos_sun;
    if (t.shadows) {
      // Start a little off the surface, along the normal, against self-intersection.
      const Vec3 p = hits[k].point + 1e-3 * std::max(1.0, hits[k].range_m * 1e-3) * hits[k].normal;
      shadow.push_back(make_ray(p, t.sun, 0.0F, std::numeric_limits<float>::infinity()));
      shadow_of.push_back(static_cast<std::uint32_t>(k));
    }
  }
  if (!shadow.empty()) {
    RTCIntersectContext shadow_context;
    rtcInitIntersectContext(&shadow_context);
    shadow_context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // parallel rays from neighbouring points
    rtcOccluded1M(raw, &shadow_context, shadow.data(), static_cast<unsigned>(shadow.size()), sizeof(RTCRay));
    for (std::size_t s = 0; s < shadow.size(); ++s) {
      // Embree marks an occluded ray by setting tfar to -inf.
      if (shadow[s].tfar < 0.0F) direct[shadow_of[s]] = 0.0;
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    const bool hit = rayhits[k].hit.geomID != RTC_INVALID_GEOMETRY_ID;
    shade(static_cast<std::size_t>(pix[k]), hit ? &hits[k] : nullptr, direct[k]);
  }
  return hit_count;
}

/// Row blocks of `rows_per_task` rows on oneTBB workers; the hits summed in block order.
template <class Rows>
std::uint64_t for_row_blocks(std::uint32_t height, std::uint32_t rows_per_task, Rows&& rows) {
  const std::uint32_t tasks = (height + rows_per_task - 1) / rows_per_task;
  std::vector<std::uint64_t> task_hits(tasks, 0);
  tbb::parallel_for(tbb::blocked_range<std::uint32_t>(0, tasks, 1), [&](const tbb::blocked_range<std::uint32_t>& r) {
    for (std::uint32_t t = r.begin(); t < r.end(); ++t) {
      task_hits[t] = rows(t * rows_per_task, std::min(height, (t + 1) * rows_per_task));
    }
  });
  std::uint64_t hits = 0;
  for (std::uint64_t h : task_hits) hits += h;
  return hits;
}

}  // namespace

Tracing CameraRenderer::trace_setup(const world::Scene& scene, const Isometry3& T_world_sensor, const Vec3& sun,
                                    bool shadows) const {
  return Tracing{scene,
                 T_world_sensor.linear(),
                 T_world_sensor.translation(),
                 sun.normalized(),
                 shadows,
                 static_cast<float>(near_m_),
                 static_cast<float>(far_m_),
                 width_,
                 dir_};
}

Image CameraRenderer::blank(const char* encoding) const {
  Image image = Image::make(width_, height_, encoding);
  image.fx_px = intrinsics_.fx_px;
  image.fy_px = intrinsics_.fy_px;
  image.cx_px = intrinsics_.cx_px;
  image.cy_px = intrinsics_.cy_px;
  if (intrinsics_.distorted()) image.distortion.assign(intrinsics_.distortion.begin(), intrinsics_.distortion.end());
  return image;
}

CameraRenderer::Frame CameraRenderer::render(const world::Scene& scene, const Isometry3& T_world_sensor,
                                             const CameraShading& shading, Parts parts) const {
  const bool with_depth = parts.depth;
  Frame frame;
  frame.image = blank(encoding_.c_str());
  if (with_depth) frame.depth = blank("32FC1");
  if (parts.object_id) frame.object_id = blank("32SC1");
  std::uint8_t* ids = parts.object_id ? frame.object_id->data.data() : nullptr;
  const bool mono = encoding_ == "mono8";
  const ByteEncoder to_byte(shading.gamma);
  // The sky in linear values (for haze), and its display bytes (exact, for misses).
  std::array<double, 3> sky_linear{};
  std::array<std::uint8_t, 3> sky_bytes{};
  for (int c = 0; c < 3; ++c) {
    sky_linear[static_cast<std::size_t>(c)] = std::pow(shading.sky_rgb[static_cast<std::size_t>(c)], shading.gamma);
    sky_bytes[static_cast<std::size_t>(c)] = to_byte(sky_linear[static_cast<std::size_t>(c)]);
  }
  const std::uint8_t sky_mono = to_byte(luminance(sky_linear));
  const Tracing tracing = trace_setup(scene, T_world_sensor, shading.sun_world, shading.shadows);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::uint8_t* pixels = frame.image.data.data();
  std::uint8_t* depth = with_depth ? frame.depth->data.data() : nullptr;
  const std::uint32_t bpp = mono ? 1U : 3U;

  auto shade = [&](std::size_t i, const world::Hit* hit, double direct) {
    std::uint8_t* px = pixels + (i / width_) * frame.image.step + (i % width_) * bpp;
    if (hit == nullptr) {
      if (mono) {
        px[0] = sky_mono;
      } else {
        px[0] = sky_bytes[0];
        px[1] = sky_bytes[1];
        px[2] = sky_bytes[2];
      }
      if (depth != nullptr) std::memcpy(depth + 4 * i, &nan, 4);
      if (ids != nullptr) std::memcpy(ids + 4 * i, &world::kNoObjectId, 4);
      return;
    }
    const world::Hit& h = *hit;
    if (ids != nullptr) std::memcpy(ids + 4 * i, &h.object_id, 4);
    const auto& tint = shading.tint_rgb[static_cast<std::size_t>(hit_class_of(h.cls))];
    const double albedo = static_cast<double>(h.albedo) * shading.texture.factor(h.point);
    const double light = shading.exposure * albedo * (direct + shading.ambient);
    const double f = shading.haze_per_m > 0.0 ? std::exp(-shading.haze_per_m * h.range_m) : 1.0;
    std::array<double, 3> value{};
    for (std::size_t c = 0; c < 3; ++c) value[c] = f * light * tint[c] + (1.0 - f) * sky_linear[c];
    if (mono) {
      px[0] = to_byte(luminance(value));
    } else {
      px[0] = to_byte(value[0]);
      px[1] = to_byte(value[1]);
      px[2] = to_byte(value[2]);
    }
    if (depth != nullptr) {
      const float z = static_cast<float>(h.range_m * static_cast<double>(cos_axis_[i]));
      std::memcpy(depth + 4 * i, &z, 4);
    }
  };
  frame.hits = for_row_blocks(height_, rows_per_task,
                              [&](std::uint32_t v0, std::uint32_t v1) { return trace_rows(tracing, v0, v1, shade); });
  return frame;
}

TofFrame CameraRenderer::render_tof(const world::Scene& scene, const Isometry3& T_world_sensor,
                                    const TofShading& shading) const {
  TofFrame frame;
  frame.distance = blank("32FC1");
  frame.amplitude = blank("32FC1");
  frame.intensity = blank("32FC1");
  frame.modulation_hz = shading.modulation_hz;
  frame.emitter_electrons = shading.emitter_electrons;
  const Tracing tracing = trace_setup(scene, T_world_sensor, shading.sun_world, shading.shadows);
  std::uint8_t* distance = frame.distance.data.data();
  std::uint8_t* amplitude = frame.amplitude.data.data();
  std::uint8_t* intensity = frame.intensity.data.data();
  auto put = [](std::uint8_t* plane, std::size_t i, double value) {
    const auto f = static_cast<float>(value);
    std::memcpy(plane + 4 * i, &f, 4);
  };
  auto shade = [&](std::size_t i, const world::Hit* hit, double direct) {
    if (hit == nullptr) {
      put(distance, i, std::numeric_limits<double>::quiet_NaN());
      put(amplitude, i, 0.0);
      put(intensity, i, 0.0);
      return;
    }
    const world::Hit& h = *hit;
    const double albedo = static_cast<double>(h.albedo) * shading.texture.factor(h.point);
    // The emitter sits at the camera: its light comes in along the ray, falls off with r^2.
    const double a = shading.emitter_electrons * albedo * h.cos_incidence / (h.range_m * h.range_m);
    const double background = shading.sun_electrons * albedo * (direct + shading.ambient);
    put(distance, i, h.range_m);
    put(amplitude, i, a);
    put(intensity, i, a + background);
  };
  (void)for_row_blocks(height_, rows_per_task,
                       [&](std::uint32_t v0, std::uint32_t v1) { return trace_rows(tracing, v0, v1, shade); });
  return frame;
}

Isometry3 CameraSensor::T_sensor_optical() {
  Isometry3 T = Isometry3::Identity();
  // Columns: the optical axes (x right, y down, z forward) in the sensor frame.
  T.linear() << 0.0, 0.0, 1.0,  //
      -1.0, 0.0, 0.0,           //
      0.0, -1.0, 0.0;
  return T;
}

CameraSensor::CameraSensor(const ComponentContext& ctx, const Defaults& defaults)
    : MountedSensor(ctx, 1.0, 1.2),
      encoding_(param<std::string>("encoding", defaults.encoding).one_of({"rgb8", "mono8"}).doc("pixel format")),
      depth_on_(param<bool>("depth", defaults.depth).doc("also publish the depth image on port 'depth'")),
      texture_seed_(derive_seed(ctx.scenario_seed, "surface texture")),
      object_ids_on_(param<bool>("object_ids", defaults.object_ids)
                         .doc("also publish the per-pixel object ids (32SC1, truth) on port 'object_id'")),
      texture_contrast_(param<double>("texture_contrast", defaults.texture_contrast).range(0.0, 1.0)
                            .doc("surface texture: albedo varies by up to this fraction (procedural, from the "
                                 "scenario seed; 0: plain materials)")) {}

CameraShading CameraSensor::shading() const {
  CameraShading s;
  s.sun_world = sun_direction(sun_);
  s.shadows = shadows_.value();
  s.ambient = ambient_.value();
  s.exposure = exposure_.value();
  s.gamma = gamma_.value();
  s.haze_per_m = haze_.value();
  s.sky_rgb = rgb_param(sky_.value(), "sky_rgb", 1.0);
  const auto ground = rgb_param(tint_ground_.value(), "tint_ground_rgb", 100.0);
  s.tint_rgb[static_cast<std::size_t>(HitClass::kNone)] = ground;
  s.tint_rgb[static_cast<std::size_t>(HitClass::kGround)] = ground;
  s.tint_rgb[static_cast<std::size_t>(HitClass::kRock)] = rgb_param(tint_rock_.value(), "tint_rock_rgb", 100.0);
  s.tint_rgb[static_cast<std::size_t>(HitClass::kTree)] = rgb_param(tint_tree_.value(), "tint_tree_rgb", 100.0);
  s.tint_rgb[static_cast<std::size_t>(HitClass::kClutter)] = rgb_param(tint_clutter_.value(), "tint_clutter_rgb", 100.0);
  s.tint_rgb[static_cast<std::size_t>(HitClass::kOther)] = ground;
  s.texture.contrast = texture_contrast_.value();
  s.texture.wavelength_m = texture_wavelength_.value();
  s.texture.seed = texture_seed_;
  return s;
}

CameraIntrinsics CameraSensor::intrinsics() const {
  const auto width = static_cast<std::uint32_t>(width_.value());
  const double fx = fx_.value() > 0.0 ? fx_.value() : 0.5 * static_cast<double>(width) / std::tan(0.5 * hfov_.value());
  return CameraIntrinsics::centred(width, static_cast<std::uint32_t>(height_.value()), fx);
}

void CameraSensor::configure() {
  MountedSensor::configure();
  declare_frame(optical_frame(name()), name(), T_sensor_optical());
  if (!(far_.value() > near_.value())) {
    throw InputError(fmt::format("far_m ({}) must be larger than near_m ({})", far_.value(), near_.value()));
  }
  (void)shading();  // checks the colour parameters
  world_ = &require_world();
  renderer_.emplace(intrinsics(), encoding_.value(), near_.value(), far_.value());
}

Camera::Camera(const ComponentContext& ctx) : CameraSensor(ctx, Defaults{}) {}

void Camera::configure() { CameraSensor::configure(); }

CameraRenderer::Frame Camera::render_from(const Isometry3& T_world_sensor) const {
  return renderer().render(scene_world().scene(), T_world_sensor, shading(), parts());
}

void Camera::tick(TimeNs now) {
  const auto pose = sensor_pose();
  if (!pose) return;
  const auto t0 = std::chrono::steady_clock::now();
  CameraRenderer::Frame frame = render_from(*pose);
  render_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++frames_;
  pixels_ += static_cast<std::uint64_t>(frame.image.width) * frame.image.height;
  hits_ += frame.hits;
  image_.publish(now, std::move(frame.image));
  if (frame.depth) depth_.publish(now, std::move(*frame.depth));
  if (frame.object_id) object_id_.publish(now, std::move(*frame.object_id));
}

nlohmann::json Camera::report() const {
  return {{"frames", frames_},
          {"width_px", width_.value()},
          {"height_px", height_.value()},
          {"fx_px", renderer().fx_px()},
          {"hit_fraction", pixels_ > 0 ? static_cast<double>(hits_) / static_cast<double>(pixels_) : 0.0},
          {"render_ms_per_frame", frames_ > 0 ? 1e3 * render_s_ / static_cast<double>(frames_) : 0.0}};
}

}  // namespace vtb::sim
