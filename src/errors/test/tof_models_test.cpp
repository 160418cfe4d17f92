// Time-of-flight error models, driven through process() with fixed seeds on hand-made frames
// (their formulas), and on a board (bypass). Statistical tolerances are multiples of the
// standard error.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "test_support.hpp"
#include "vtb/core/error.hpp"
#include "vtb/errors/tof_models.hpp"

namespace vtb::errors {
namespace {

using test::make;
using test::sample;

constexpr double kF = 100.0;            // focal length, px
constexpr double kModulation = 20e6;    // L = 7.4948 m
constexpr double kEmitter = 2e4;

struct Pixel {
  double distance, amplitude, intensity;
};

/// A width x height frame whose pixel (u, v) is fill(u, v); principal point at the centre.
TofFrame frame_of(int width, int height, const std::function<Pixel(int, int)>& fill) {
  TofFrame f;
  for (Image* image : {&f.distance, &f.amplitude, &f.intensity}) {
    *image = Image::make(static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height), "32FC1");
    image->fx_px = image->fy_px = kF;
    image->cx_px = 0.5 * (width - 1);
    image->cy_px = 0.5 * (height - 1);
  }
  f.modulation_hz = kModulation;
  f.emitter_electrons = kEmitter;
  TofPlanes p = TofPlanes::of(f);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Pixel px = fill(u, v);
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u);
      p.distance[i] = static_cast<float>(px.distance);
      p.amplitude[i] = static_cast<float>(px.amplitude);
      p.intensity[i] = static_cast<float>(px.intensity);
    }
  }
  p.store(f);
  return f;
}

TofFrame uniform(int width, int height, Pixel px) {
  return frame_of(width, height, [px](int, int) { return px; });
}

double L() { return 299792458.0 / (2.0 * kModulation); }

TEST(TofFrame, ValidatesItsImagesAndRoundTripsThroughJson) {
  const TofFrame f = uniform(8, 6, {3.0, 100.0, 200.0});
  EXPECT_NO_THROW(f.validate());
  EXPECT_NEAR(f.unambiguous_range_m(), 7.49481145, 1e-8);
  EXPECT_EQ(PayloadTraits<TofFrame>::from_json(PayloadTraits<TofFrame>::to_json(f)), f);
  TofFrame other_size = f;
  other_size.amplitude = Image::make(4, 6, "32FC1");
  EXPECT_THROW(other_size.validate(), InputError);
  TofFrame bytes = f;
  bytes.intensity = Image::make(8, 6, "mono8");
  EXPECT_THROW(bytes.validate(), InputError);
  TofFrame no_modulation = f;
  no_modulation.modulation_hz = 0.0;
  EXPECT_THROW(no_modulation.validate(), InputError);
}

TEST(TofNoise, DistanceNoiseFollowsThePhaseSamplesShotAndReadNoise) {
  // Four samples of offset + A cos(phi - k pi / 2), each with variance (its electrons + read^2):
  // sigma_phi = sqrt((I + read^2) / 2) / A, sigma_r = L sigma_phi / (2 pi), at high SNR.
  for (const double a : {1000.0, 250.0}) {
    const double intensity = 3000.0;
    auto m = make<TofNoise>({{"read_sigma_electrons", 20.0}, {"min_amplitude_electrons", 0.0}});
    const auto out = m->process(sample<TofFrame>(0, uniform(100, 100, {3.0, a, intensity})));
    ASSERT_TRUE(out);
    const TofPlanes p = TofPlanes::of(*out);
    double sum = 0.0, sum2 = 0.0;
    for (float r : p.distance) {
      sum += r;
      sum2 += static_cast<double>(r) * r;
    }
    const double n = static_cast<double>(p.distance.size());
    const double mean = sum / n;
    const double sd = std::sqrt(sum2 / n - mean * mean);
    const double expected = L() / (2.0 * std::numbers::pi) * std::sqrt((intensity + 400.0) / 2.0) / a;
    // 10 000 pixels: SE of the sd 0.7 %, of the mean sd / 100.
    EXPECT_NEAR(sd, expected, 0.03 * expected) << "A " << a;
    EXPECT_NEAR(mean, 3.0, 4.0 * sd / 100.0) << "A " << a;
  }
  // The same seed gives the same frame, another seed another.
  const TofFrame in = uniform(20, 20, {3.0, 500.0, 1500.0});
  EXPECT_EQ(make<TofNoise>()->process(sample<TofFrame>(0, in)), make<TofNoise>()->process(sample<TofFrame>(0, in)));
  EXPECT_NE(make<TofNoise>()->process(sample<TofFrame>(0, in)), make<TofNoise>({}, 43)->process(sample<TofFrame>(0, in)));
}

TEST(TofNoise, WeakReturnsBelowTheAmplitudeThresholdGiveNoDistance) {
  auto m = make<TofNoise>({{"min_amplitude_electrons", 100.0}});
  const TofPlanes weak = TofPlanes::of(*m->process(sample<TofFrame>(0, uniform(50, 20, {6.0, 5.0, 400.0}))));
  int valid = 0;
  for (float r : weak.distance) valid += std::isfinite(r) ? 1 : 0;
  // The measured amplitude of 5 e- in noise of sigma 20 e- per component is nearly Rayleigh:
  // P(> 100 e-) = exp(-100^2 / (2 x 20^2)) = 4e-6 per pixel.
  EXPECT_EQ(valid, 0);
  const TofPlanes strong = TofPlanes::of(*m->process(sample<TofFrame>(0, uniform(50, 20, {6.0, 2000.0, 4000.0}))));
  for (float r : strong.distance) EXPECT_TRUE(std::isfinite(r));
  EXPECT_EQ(m->report()["below_amplitude_threshold"], 1000);
  // Pixels without a return stay without one.
  const TofPlanes none = TofPlanes::of(*m->process(sample<TofFrame>(0, uniform(4, 4, {NAN, 0.0, 0.0}))));
  for (float r : none.distance) EXPECT_TRUE(std::isnan(r));
}

TEST(TofFlyingPixels, AnEdgePixelMeasuresTheMixOfItsNeighboursPhasors) {
  // Left half at 2 m, right half at 5 m (amplitude falling as 1 / r^2).
  auto fill = [](int u, int) { return u < 10 ? Pixel{2.0, 2000.0, 3000.0} : Pixel{5.0, 320.0, 1000.0}; };
  const TofFrame in = frame_of(20, 10, fill);
  const double m = 0.3;
  const TofPlanes p = TofPlanes::of(*make<TofFlyingPixels>({{"mix", m}})->process(sample<TofFrame>(0, in)));
  auto z = [](double r, double a) { return std::polar(a, 2.0 * std::numbers::pi * r / L()); };
  // Pixel (9, 5): 5 of its 8 neighbours in front, 3 behind.
  const std::complex<double> mixed = (1.0 - m) * z(2.0, 2000.0) + m * (5.0 * z(2.0, 2000.0) + 3.0 * z(5.0, 320.0)) / 8.0;
  const double phase = std::remainder(std::arg(mixed) - 2.0 * std::numbers::pi * 2.0 / L(), 2.0 * std::numbers::pi);
  EXPECT_NEAR(p.distance[5 * 20 + 9], 2.0 + L() * phase / (2.0 * std::numbers::pi), 1e-5);
  EXPECT_NEAR(p.amplitude[5 * 20 + 9], std::abs(mixed), 1e-2);
  // Edge pixels fly between the surfaces; pixels two away from the edge keep their distance.
  for (int v = 0; v < 10; ++v) {
    for (const int u : {9, 10}) {
      const float r = p.distance[static_cast<std::size_t>(v * 20 + u)];
      EXPECT_GT(r, 2.01F) << u << "," << v;
      EXPECT_LT(r, 4.99F) << u << "," << v;
    }
    for (const int u : {0, 5, 8, 11, 14, 19}) {
      EXPECT_NEAR(p.distance[static_cast<std::size_t>(v * 20 + u)], u < 10 ? 2.0 : 5.0, 1e-4) << u << "," << v;
    }
  }
  // mix 0: nothing changes.
  EXPECT_EQ(make<TofFlyingPixels>({{"mix", 0.0}})->process(sample<TofFrame>(0, in)), in);
}

TEST(TofFlyingPixels, APixelWithoutReturnBesideASurfaceGetsItsLight) {
  // A surface at 3 m in the left half, nothing (sky) in the right half: the first sky column
  // picks up the surface's light at the surface's distance.
  auto fill = [](int u, int) { return u < 10 ? Pixel{3.0, 1000.0, 1500.0} : Pixel{NAN, 0.0, 0.0}; };
  const TofPlanes p = TofPlanes::of(*make<TofFlyingPixels>({{"mix", 0.3}})->process(sample<TofFrame>(0, frame_of(20, 10, fill))));
  EXPECT_NEAR(p.distance[5 * 20 + 10], 3.0, 1e-4);
  EXPECT_NEAR(p.amplitude[5 * 20 + 10], 0.3 * 3.0 / 8.0 * 1000.0, 0.5);
  EXPECT_TRUE(std::isnan(p.distance[5 * 20 + 12]));
}

// A pinhole scene of planes in the optical frame (x right, y down, z forward): the nearest plane
// along each ray, its amplitude from the radiometry of sim.tof_camera (albedo 0.5).
struct Plane {
  Vec3 normal;   // unit, facing the camera
  double offset; // n . p = offset
};

TofFrame planes_frame(const std::vector<Plane>& planes, int width = 80, int height = 60) {
  return frame_of(width, height, [&](int u, int v) {
    const Vec3 d = Vec3((u - 0.5 * (width - 1)) / kF, (v - 0.5 * (height - 1)) / kF, 1.0).normalized();
    double best = INFINITY;
    double cos_incidence = 0.0;
    for (const Plane& pl : planes) {
      const double dn = pl.normal.dot(d);
      if (dn >= 0.0) continue;  // seen from behind or edge-on
      const double t = pl.offset / dn;
      if (t > 0.0 && t < best) {
        best = t;
        cos_incidence = -dn;
      }
    }
    if (!std::isfinite(best)) return Pixel{NAN, 0.0, 0.0};
    const double a = kEmitter * 0.5 * cos_incidence / (best * best);
    return Pixel{best, a, a + 100.0};
  });
}

/// The one-bounce distance of the receiver seen at pixel (u, v) of planes_frame({wall, floor}),
/// integrated independently of the model: over a 2 mm grid on the other plane, in the scene's
/// coordinates, every point the camera's pixels cover lights the receiver as a Lambertian
/// reflector of the emitter's light.
double corner_distance(int u, int v, const Plane& receiver_plane, const Plane& source_plane, bool source_is_floor) {
  const Vec3 d = Vec3((u - 39.5) / kF, (v - 29.5) / kF, 1.0).normalized();
  const double r = receiver_plane.offset / receiver_plane.normal.dot(d);
  const Vec3 p = r * d;
  const Vec3 ni = receiver_plane.normal;
  const double cos_i = -ni.dot(d);
  const double albedo = 0.5;
  std::complex<double> z = std::polar(kEmitter * albedo * cos_i / (r * r), 2.0 * std::numbers::pi * r / L());
  const double step = 0.002;
  for (double a = -2.0; a < 2.0; a += step) {
    for (double b = -1.5; b < 4.0; b += step) {
      // Floor: (x, 0.6, z) with a = x, b = z; wall: (x, y, 4) with a = x, b = y.
      const Vec3 q = source_is_floor ? Vec3(a + 0.5 * step, 0.6, b + 0.5 * step) : Vec3(a + 0.5 * step, b + 0.5 * step, 4.0);
      if (source_is_floor ? q.z() > 4.0 : q.y() > 0.6) continue;  // hidden behind the other plane
      const double uq = 39.5 + kF * q.x() / q.z(), vq = 29.5 + kF * q.y() / q.z();
      if (uq < -0.5 || uq > 79.5 || vq < -0.5 || vq > 59.5) continue;  // outside the image
      const double rq = q.norm();
      const double cos_q = -source_plane.normal.dot(q / rq);
      const Vec3 to_q = q - p;
      const double dq = to_q.norm();
      const double out = -source_plane.normal.dot(to_q) / dq;
      const double in = ni.dot(to_q) / dq;
      if (out <= 0.0 || in <= 0.0) continue;
      const double irradiance = kEmitter * cos_q / (rq * rq);
      const double g = albedo / std::numbers::pi * irradiance * out * in / (dq * dq) * step * step;
      z += albedo * g * std::polar(1.0, std::numbers::pi * (rq + dq + r) / L());
    }
  }
  return r + L() * std::remainder(std::arg(z) - 2.0 * std::numbers::pi * r / L(), 2.0 * std::numbers::pi) /
                 (2.0 * std::numbers::pi);
}

TEST(TofMultipath, AFlatWallHasNoneAConcaveCornerMakesDistancesLonger) {
  // A wall facing the camera at 4 m: light bounces between no two points of one plane.
  const Plane wall{Vec3(0, 0, -1), -4.0};
  const TofFrame flat = planes_frame({wall});
  EXPECT_EQ(make<TofMultipath>()->process(sample<TofFrame>(0, flat)), flat);
  // The wall and a floor 0.6 m below the camera (y down): a concave corner along the wall's foot,
  // which is at row v = cy + 0.6 / 4 x f = 29.5 + 15 = 44.5.
  const Plane floor{Vec3(0, -1, 0), -0.6};
  const TofFrame corner = planes_frame({wall, floor});
  const TofPlanes in = TofPlanes::of(corner);
  const TofPlanes out = TofPlanes::of(*make<TofMultipath>({{"source_stride_px", 1}, {"receiver_stride_px", 1}})->process(sample<TofFrame>(0, corner)));
  // The wall 1.4 m above the floor, and the floor 1.1 m in front of the wall (seen at a grazing
  // 12 deg, so the light from the wall is a large part of what it returns).
  const double wall_expected = corner_distance(40, 10, wall, floor, true);
  const double floor_expected = corner_distance(40, 50, floor, wall, false);
  const double wall_r = in.distance[10 * 80 + 40], floor_r = in.distance[50 * 80 + 40];
  EXPECT_GT(wall_expected - wall_r, 0.005);
  EXPECT_GT(floor_expected - floor_r, 0.05);
  EXPECT_NEAR(out.distance[10 * 80 + 40] - wall_r, wall_expected - wall_r, 0.05 * (wall_expected - wall_r));
  EXPECT_NEAR(out.distance[50 * 80 + 40] - floor_r, floor_expected - floor_r, 0.05 * (floor_expected - floor_r));
  // Every distance grows or stays; the light adds to the intensity.
  for (std::size_t i = 0; i < in.distance.size(); ++i) {
    EXPECT_GE(out.distance[i] - in.distance[i], -1e-4) << i;
    EXPECT_GE(out.intensity[i], in.intensity[i]);
  }
  // The defaults (sources every 4 pixels, gathered every 2 and interpolated on a surface) are
  // close to the full sum: the floor pixel within 5 %, every pixel within 2 cm (the steepest
  // change, 0.3 m over the few rows in front of the wall's foot, is where they differ most).
  const TofPlanes coarse = TofPlanes::of(*make<TofMultipath>()->process(sample<TofFrame>(0, corner)));
  EXPECT_NEAR(coarse.distance[50 * 80 + 40] - floor_r, floor_expected - floor_r, 0.05 * (floor_expected - floor_r));
  for (std::size_t i = 0; i < in.distance.size(); ++i) EXPECT_NEAR(coarse.distance[i], out.distance[i], 0.02) << i;
}

TEST(TofMultipath, AConvexEdgeHasNone) {
  // Two planes meeting in a ridge that points at the camera (each faces away from the other).
  const Plane left{Vec3(-1, 0, -1).normalized(), -4.0 / std::sqrt(2.0)};
  const Plane right{Vec3(1, 0, -1).normalized(), -4.0 / std::sqrt(2.0)};
  // The farther of the two along each ray is hidden: a ridge, seen as the nearer... use the far one.
  const TofFrame ridge = frame_of(80, 60, [&](int u, int v) {
    const Vec3 d = Vec3((u - 39.5) / kF, (v - 29.5) / kF, 1.0).normalized();
    double best = 0.0, cos_incidence = 0.0;
    for (const Plane& pl : {left, right}) {
      const double dn = pl.normal.dot(d);
      if (dn >= 0.0) continue;
      const double t = pl.offset / dn;
      if (t > best) {  // the convex solid in front: the farther plane along the ray is its surface
        best = t;
        cos_incidence = -dn;
      }
    }
    const double a = kEmitter * 0.5 * cos_incidence / (best * best);
    return Pixel{best, a, a + 100.0};
  });
  const TofFrame out = *make<TofMultipath>({{"source_stride_px", 2}})->process(sample<TofFrame>(0, ridge));
  const TofPlanes a = TofPlanes::of(ridge);
  const TofPlanes b = TofPlanes::of(out);
  for (std::size_t i = 0; i < a.distance.size(); ++i) EXPECT_NEAR(b.distance[i], a.distance[i], 1e-4) << i;
}

TEST(TofMultipath, AFrameWithoutEmitterStrengthIsAnError) {
  TofFrame f = uniform(8, 8, {3.0, 100.0, 200.0});
  f.emitter_electrons = 0.0;
  EXPECT_THROW((void)make<TofMultipath>()->process(sample<TofFrame>(0, f)), InputError);
}

TEST(TofSaturation, TheFullestSampleAgainstTheWellLessTheSuppressedBackground) {
  // A = 1000, background 39 000: fullest sample 1000 + 40 000 = 41 000.
  const TofFrame sunny = uniform(4, 4, {3.0, 1000.0, 40000.0});
  const TofPlanes out = TofPlanes::of(*make<TofSaturation>({{"full_well_electrons", 40000.0}})->process(sample<TofFrame>(0, sunny)));
  for (std::size_t i = 0; i < out.distance.size(); ++i) {
    EXPECT_TRUE(std::isnan(out.distance[i]));
    EXPECT_EQ(out.amplitude[i], 0.0F);
    EXPECT_EQ(out.intensity[i], 40000.0F);
  }
  auto wide = make<TofSaturation>({{"full_well_electrons", 41001.0}});
  EXPECT_EQ(wide->process(sample<TofFrame>(0, sunny)), sunny);
  // Suppressing 2 000 electrons of background: 39 000 fits a 40 000 well.
  const TofPlanes kept = TofPlanes::of(*make<TofSaturation>({{"full_well_electrons", 40000.0}, {"sbi_electrons", 2000.0}})
                                            ->process(sample<TofFrame>(0, sunny)));
  EXPECT_FLOAT_EQ(kept.distance[0], 3.0F);
  EXPECT_EQ(wide->report()["saturated"], 0);
}

TEST(TofWrapAround, DistancesBeyondTheUnambiguousRangeFold) {
  auto fill = [](int u, int) { return Pixel{u == 0 ? 3.0 : u == 1 ? 10.0 : u == 2 ? 7.6 : 16.0, 100.0, 200.0}; };
  const TofFrame in = frame_of(4, 1, fill);
  const TofPlanes p = TofPlanes::of(*make<TofWrapAround>()->process(sample<TofFrame>(0, in)));
  EXPECT_FLOAT_EQ(p.distance[0], 3.0F);
  EXPECT_NEAR(p.distance[1], 10.0 - L(), 1e-5);
  EXPECT_NEAR(p.distance[2], 7.6 - L(), 1e-5);
  EXPECT_NEAR(p.distance[3], 16.0 - 2.0 * L(), 1e-5);
  // 10 MHz: 14.99 m, the 10 m stay.
  TofFrame slow = in;
  slow.modulation_hz = 10e6;
  EXPECT_NEAR(TofPlanes::of(*make<TofWrapAround>()->process(sample<TofFrame>(0, slow))).distance[1], 10.0, 1e-5);
}

TEST(TofErrorModels, ABrokenFrameIsAnInputErrorNamingTheModel) {
  TofFrame f = uniform(8, 8, {3.0, 100.0, 200.0});
  f.amplitude = Image::make(4, 4, "32FC1");
  try {
    (void)make<TofNoise>({}, 42, "tof_noise")->process(sample<TofFrame>(0, f));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tof_noise"), std::string::npos) << e.what();
  }
}

TEST(TofErrorModels, ADisabledChainPassesTheSameFramesThrough) {
  const std::vector<std::pair<std::string, std::string>> models{
      {"error.tof_multipath", "strength: 2"},       {"error.tof_flying_pixels", "mix: 0.5"},
      {"error.tof_saturation", "full_well_electrons: 10"}, {"error.tof_noise", "read_sigma_electrons: 50"},
      {"error.tof_wrap_around", ""},                {"error.timing.tof", "latency_s: 0.05, drop_probability: 0.5"},
  };
  auto chain = [&](bool enabled) {
    std::string yaml = "seed: 1\nduration: 1\ncomponents:\n  - name: src\n    type: test.tof_source\n";
    std::string connections = "connections:\n";
    std::string previous = "src.out";
    for (std::size_t k = 0; k < models.size(); ++k) {
      const std::string name = "m" + std::to_string(k);
      yaml += "  - name: " + name + "\n    type: " + models[k].first + "\n    params: {enabled: " +
              (enabled ? "true" : "false") + (models[k].second.empty() ? "" : ", " + models[k].second) + "}\n";
      connections += "  - " + previous + " -> " + name + ".in\n";
      previous = name + ".out";
    }
    yaml += "  - name: sink\n    type: test.tof_sink\n" + connections + "  - " + previous + " -> sink.in\n";
    auto board = test::board_from(yaml);
    static_cast<test::Source<TofFrame>&>(board->get("src")).value = planes_frame({{Vec3(0, 0, -1), -9.0}, {Vec3(0, -1, 0), -0.6}});
    test::run(*board, 1.0);
    return board;
  };
  const auto off = chain(false);
  const auto& src = static_cast<test::Source<TofFrame>&>(off->get("src")).published;
  const auto& got = static_cast<test::Sink<TofFrame>&>(off->get("sink")).samples;
  ASSERT_EQ(got.size(), src.size());
  ASSERT_GE(got.size(), 10U);
  for (std::size_t k = 0; k < got.size(); ++k) EXPECT_EQ(got[k].payload, src[k].payload) << "the very same frame";
  const auto on = chain(true);
  const auto& changed = static_cast<test::Sink<TofFrame>&>(on->get("sink")).samples;
  ASSERT_FALSE(changed.empty());
  EXPECT_NE(changed[0].value(), src[0].value());
}

}  // namespace
}  // namespace vtb::errors
