#include "vtb/errors/tof_models.hpp"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstring>
#include <limits>
#include <numbers>

#include "vtb/core/error.hpp"
#include "vtb/sensors/sim/camera.hpp"

namespace vtb::errors {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void read_plane(const Image& image, std::vector<float>& plane) {
  plane.resize(static_cast<std::size_t>(image.width) * image.height);
  for (std::uint32_t v = 0; v < image.height; ++v) {
    std::memcpy(plane.data() + static_cast<std::size_t>(v) * image.width,
                image.data.data() + static_cast<std::size_t>(v) * image.step, 4 * static_cast<std::size_t>(image.width));
  }
}

void write_plane(const std::vector<float>& plane, Image& image) {
  for (std::uint32_t v = 0; v < image.height; ++v) {
    std::memcpy(image.data.data() + static_cast<std::size_t>(v) * image.step,
                plane.data() + static_cast<std::size_t>(v) * image.width, 4 * static_cast<std::size_t>(image.width));
  }
}

/// The distance measured from phasor z of a pixel whose distance was r (unwrapped about r).
double distance_from(std::complex<double> z, double r, double L) {
  return r + L * wrap_angle(std::arg(z) - kTwoPi * r / L) / kTwoPi;
}

}  // namespace

TofPlanes TofPlanes::of(const TofFrame& frame) {
  TofPlanes p;
  p.width = frame.distance.width;
  p.height = frame.distance.height;
  read_plane(frame.distance, p.distance);
  read_plane(frame.amplitude, p.amplitude);
  read_plane(frame.intensity, p.intensity);
  return p;
}

void TofPlanes::store(TofFrame& frame) const {
  write_plane(distance, frame.distance);
  write_plane(amplitude, frame.amplitude);
  write_plane(intensity, frame.intensity);
}

std::optional<TofFrame> TofErrorModel::process(const Sample<TofFrame>& in) {
  const TofFrame& frame = in.value();
  try {
    frame.validate();
  } catch (const InputError& e) {
    throw InputError(fmt::format("{} ({}): {} (on input 'in')", name(), type(), e.what()), std::nullopt,
                     "connect a sim.tof_camera's frame or another error.tof_* model");
  }
  TofPlanes planes = TofPlanes::of(frame);
  apply(planes, frame);
  TofFrame out = frame;
  planes.store(out);
  return out;
}

// ---- noise: the four phase samples ----

TofNoise::TofNoise(const ComponentContext& ctx) : TofErrorModel(ctx) {}

void TofNoise::start(TimeNs) { noise_rng_ = rng().fork("phase samples"); }

void TofNoise::apply(TofPlanes& p, const TofFrame& frame) {
  const double L = frame.unambiguous_range_m();
  const double read = read_sigma_.value();
  const bool shot = shot_.value();
  const double min_amplitude = min_amplitude_.value();
  for (std::size_t i = 0; i < p.distance.size(); ++i) {
    const double r = p.distance[i];
    if (!std::isfinite(r)) continue;
    ++pixels_;
    const double a = p.amplitude[i];
    const double offset = p.intensity[i];
    const double phi = kTwoPi * r / L;
    // Sample k at phase k pi / 2: s_k = offset + a cos(phi - k pi / 2).
    std::array<double, 4> s{offset + a * std::cos(phi), offset + a * std::sin(phi), offset - a * std::cos(phi),
                            offset - a * std::sin(phi)};
    for (double& x : s) {
      const double mean = std::max(x, 0.0);
      if (shot) x = mean < 20.0 ? static_cast<double>(noise_rng_.poisson(mean)) : mean + std::sqrt(mean) * noise_rng_.normal();
      if (read > 0.0) x += read * noise_rng_.normal();
    }
    const std::complex<double> z(0.5 * (s[0] - s[2]), 0.5 * (s[1] - s[3]));
    const double measured = std::abs(z);
    p.amplitude[i] = static_cast<float>(measured);
    p.intensity[i] = static_cast<float>(0.25 * (s[0] + s[1] + s[2] + s[3]));
    if (measured < min_amplitude || measured == 0.0) {
      p.distance[i] = kNaN;
      ++rejected_;
    } else {
      p.distance[i] = static_cast<float>(distance_from(z, r, L));
    }
  }
}

nlohmann::json TofNoise::report() const {
  return {{"pixels", pixels_},
          {"below_amplitude_threshold", rejected_},
          {"rejected_fraction", pixels_ > 0 ? static_cast<double>(rejected_) / static_cast<double>(pixels_) : 0.0}};
}

// ---- flying pixels ----

TofFlyingPixels::TofFlyingPixels(const ComponentContext& ctx) : TofErrorModel(ctx) {}

void TofFlyingPixels::apply(TofPlanes& p, const TofFrame& frame) {
  const double L = frame.unambiguous_range_m();
  const double m = mix_.value();
  const auto w = static_cast<int>(p.width);
  const auto h = static_cast<int>(p.height);
  std::vector<std::complex<double>> z(p.distance.size());
  for (std::size_t i = 0; i < z.size(); ++i) {
    if (std::isfinite(p.distance[i])) z[i] = std::polar(static_cast<double>(p.amplitude[i]), kTwoPi * p.distance[i] / L);
  }
  const std::vector<float> distance = p.distance;
  const std::vector<float> intensity = p.intensity;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * p.width + static_cast<std::size_t>(u);
      std::complex<double> sum = 0.0;
      double intensity_sum = 0.0;
      int count = 0;
      // The strongest neighbour's distance unwraps the phase of a pixel without its own return.
      double reference = std::isfinite(distance[i]) ? static_cast<double>(distance[i]) : kNaN;
      double strongest = -1.0;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          if ((du == 0 && dv == 0) || u + du < 0 || u + du >= w || v + dv < 0 || v + dv >= h) continue;
          const std::size_t j = static_cast<std::size_t>(v + dv) * p.width + static_cast<std::size_t>(u + du);
          ++count;
          sum += z[j];
          intensity_sum += intensity[j];
          if (!std::isfinite(distance[i]) && std::isfinite(distance[j]) && p.amplitude[j] > strongest) {
            strongest = p.amplitude[j];
            reference = distance[j];
          }
        }
      }
      if (count == 0) continue;  // a 1 x 1 image
      const std::complex<double> mixed = (1.0 - m) * z[i] + m * sum / static_cast<double>(count);
      p.intensity[i] = static_cast<float>((1.0 - m) * intensity[i] + m * intensity_sum / count);
      p.amplitude[i] = static_cast<float>(std::abs(mixed));
      p.distance[i] = std::isfinite(reference) && std::abs(mixed) > 0.0
                          ? static_cast<float>(distance_from(mixed, reference, L))
                          : kNaN;
    }
  }
}

// ---- multipath ----

TofMultipath::TofMultipath(const ComponentContext& ctx) : TofErrorModel(ctx) {}

void TofMultipath::apply(TofPlanes& p, const TofFrame& frame) {
  ++frames_;
  const double L = frame.unambiguous_range_m();
  const double emitter = frame.emitter_electrons;
  if (!(emitter > 0.0)) {
    throw InputError(fmt::format("{} ({}): the frame's emitter_electrons is 0, so reflected light cannot be told "
                                 "from albedo",
                                 name(), type()));
  }
  const Image& image = frame.distance;
  sim::CameraIntrinsics c;
  c.width = p.width;
  c.height = p.height;
  c.fx_px = image.fx_px;
  c.fy_px = image.fy_px;
  c.cx_px = image.cx_px;
  c.cy_px = image.cy_px;
  if (!(c.fx_px > 0.0 && c.fy_px > 0.0)) {
    throw InputError(fmt::format("{} ({}): the frame's images carry no focal length", name(), type()));
  }
  for (std::size_t k = 0; k < std::min<std::size_t>(5, image.distortion.size()); ++k) c.distortion[k] = image.distortion[k];
  const bool distorted = c.distorted();
  const std::size_t n = p.distance.size();
  const auto w = static_cast<int>(p.width);
  const auto h = static_cast<int>(p.height);

  // Points (optical frame), unit rays and solid angles per pixel.
  std::vector<Vec3> ray(n), point(n), normal(n, Vec3::Zero());
  std::vector<double> omega(n);
  std::vector<char> valid(n, 0);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * p.width + static_cast<std::size_t>(u);
      double x = (u - c.cx_px) / c.fx_px;
      double y = (v - c.cy_px) / c.fy_px;
      if (distorted) {
        const auto ideal = c.undistort(x, y);
        x = ideal[0];
        y = ideal[1];
      }
      const double norm = std::sqrt(x * x + y * y + 1.0);
      ray[i] = Vec3(x, y, 1.0) / norm;
      const double cos_axis = 1.0 / norm;
      omega[i] = cos_axis * cos_axis * cos_axis / (c.fx_px * c.fy_px);
      const double r = p.distance[i];
      valid[i] = std::isfinite(r) && r > 0.0 && p.amplitude[i] > 0.0;
      if (valid[i]) point[i] = r * ray[i];
    }
  }
  // Normals from the neighbours, on each axis the side whose point is nearer (no normal across
  // a depth edge), facing the camera.
  auto side = [&](std::size_t i, int u, int v, int du, int dv) -> std::optional<Vec3> {
    std::optional<Vec3> best;
    double best_len = std::numeric_limits<double>::infinity();
    for (const int s : {-1, 1}) {
      const int uu = u + s * du, vv = v + s * dv;
      if (uu < 0 || uu >= w || vv < 0 || vv >= h) continue;
      const std::size_t j = static_cast<std::size_t>(vv) * p.width + static_cast<std::size_t>(uu);
      if (!valid[j]) continue;
      const Vec3 t = static_cast<double>(s) * (point[j] - point[i]);
      if (t.norm() < best_len) {
        best_len = t.norm();
        best = t;
      }
    }
    return best;
  };
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * p.width + static_cast<std::size_t>(u);
      if (!valid[i]) continue;
      const auto tu = side(i, u, v, 1, 0);
      const auto tv = side(i, u, v, 0, 1);
      if (!tu || !tv) continue;
      Vec3 nrm = tu->cross(*tv);
      if (nrm.norm() == 0.0) continue;
      nrm.normalize();
      if (nrm.dot(ray[i]) > 0.0) nrm = -nrm;
      normal[i] = nrm;
    }
  }
  // The sources: every stride-th pixel with a normal, standing for its stride x stride block;
  // held as columns for the inner loop.
  struct Sources {
    std::vector<double> x, y, z, nx, ny, nz;
    std::vector<double> weight;       ///< albedo / pi x solid angle of the block
    std::vector<double> min_d2;       ///< the block's area on the surface: no closer distance is resolved
    std::vector<double> re, im;       ///< exp(i pi r / L): the camera-to-source leg
    void add(const Vec3& p, const Vec3& nrm, double w, double area, std::complex<double> phase) {
      x.push_back(p.x()), y.push_back(p.y()), z.push_back(p.z());
      nx.push_back(nrm.x()), ny.push_back(nrm.y()), nz.push_back(nrm.z());
      weight.push_back(w), min_d2.push_back(area), re.push_back(phase.real()), im.push_back(phase.imag());
    }
  } sources;
  const auto stride = static_cast<int>(stride_.value());
  const double max_albedo = max_albedo_.value();
  for (int v = stride / 2; v < h; v += stride) {
    for (int u = stride / 2; u < w; u += stride) {
      const std::size_t j = static_cast<std::size_t>(v) * p.width + static_cast<std::size_t>(u);
      if (!valid[j] || normal[j].squaredNorm() == 0.0) continue;
      const double cos_j = -normal[j].dot(ray[j]);
      if (cos_j < 0.05) continue;  // grazing: its albedo cannot be told from its amplitude
      const double r = p.distance[j];
      const double albedo = std::min(max_albedo, p.amplitude[j] * r * r / (emitter * cos_j));
      const double block = omega[j] * stride * stride;
      sources.add(point[j], normal[j], albedo / std::numbers::pi * block, r * r * block / cos_j,
                  std::polar(1.0, std::numbers::pi * r / L));
    }
  }
  const std::size_t m = sources.x.size();
  // exp(i pi d / L) over one period 2 L, linearly interpolated (phase error < 1e-7 rad).
  constexpr std::size_t kTable = 8192;
  std::vector<double> cos_table(kTable + 1), sin_table(kTable + 1);
  for (std::size_t k = 0; k <= kTable; ++k) {
    cos_table[k] = std::cos(kTwoPi * static_cast<double>(k) / kTable);
    sin_table[k] = std::sin(kTwoPi * static_cast<double>(k) / kTable);
  }
  const double per_m = static_cast<double>(kTable) / (2.0 * L);

  const double strength = strength_.value();
  std::vector<std::complex<double>> indirect(n, 0.0);
  std::vector<double> indirect_offset(n, 0.0);
  // What receiver i gathers from the sources: sum of g exp(i pi (r_j + d_ij) / L), and sum of g.
  auto gather = [&](std::size_t i) {
    const double px = point[i].x(), py = point[i].y(), pz = point[i].z();
    const double qx = normal[i].x(), qy = normal[i].y(), qz = normal[i].z();
    double sum_re = 0.0, sum_im = 0.0, magnitude = 0.0;
    for (std::size_t j = 0; j < m; ++j) {
      const double dx = sources.x[j] - px, dy = sources.y[j] - py, dz = sources.z[j] - pz;
      const double out = -(sources.nx[j] * dx + sources.ny[j] * dy + sources.nz[j] * dz);  // x |d|: faces the receiver
      const double in = qx * dx + qy * dy + qz * dz;                                        // x |d|: faces the source
      if (out <= 0.0 || in <= 0.0) continue;
      const double d2 = dx * dx + dy * dy + dz * dz;
      const double g = sources.weight[j] * out * in / (d2 * std::max(d2, sources.min_d2[j]));
      const double x = std::sqrt(d2) * per_m;
      const auto k0 = static_cast<std::size_t>(x);
      const double f = x - static_cast<double>(k0);
      const std::size_t k = k0 & (kTable - 1);
      const double lc = cos_table[k] + f * (cos_table[k + 1] - cos_table[k]);
      const double ls = sin_table[k] + f * (sin_table[k + 1] - sin_table[k]);
      sum_re += g * (sources.re[j] * lc - sources.im[j] * ls);
      sum_im += g * (sources.re[j] * ls + sources.im[j] * lc);
      magnitude += g;
    }
    return std::pair(std::complex<double>(sum_re, sum_im), magnitude);
  };
  std::vector<char> receiver(n, 0);
  for (std::size_t i = 0; i < n; ++i) receiver[i] = valid[i] && normal[i].squaredNorm() > 0.0 && -normal[i].dot(ray[i]) > 0.0;
  // Gathered exactly at every receiver_stride-th pixel (the anchors), interpolated between
  // anchors that lie on the receiver's own surface (its tangent plane, a like normal), exactly
  // where they do not (depth edges, creases).
  const auto rs = static_cast<int>(receiver_stride_.value());
  std::vector<std::complex<double>> gathered(n, 0.0);
  std::vector<double> gathered_magnitude(n, 0.0);
  auto anchor = [&](int u, int v) { return u % rs == 0 && v % rs == 0; };
  std::vector<char> exact(n, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v < rows.end(); ++v) {
      for (int u = 0; u < w; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * p.width + static_cast<std::size_t>(u);
        if (receiver[i] && anchor(u, v)) {
          std::tie(gathered[i], gathered_magnitude[i]) = gather(i);
          exact[i] = 1;
        }
      }
    }
  });
  auto same_surface = [&](std::size_t a, std::size_t i) {
    return receiver[a] && normal[a].dot(normal[i]) > 0.95 &&
           std::abs((point[a] - point[i]).dot(normal[i])) < 0.02 * static_cast<double>(p.distance[i]);
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v < rows.end(); ++v) {
      for (int u = 0; u < w; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * p.width + static_cast<std::size_t>(u);
        if (!receiver[i] || anchor(u, v)) continue;
        const int u0 = u - u % rs, v0 = v - v % rs;
        const double fu = static_cast<double>(u - u0) / rs, fv = static_cast<double>(v - v0) / rs;
        std::complex<double> sum = 0.0;
        double magnitude = 0.0;
        bool ok = true;
        for (int corner = 0; corner < 4 && ok; ++corner) {
          const int du = corner & 1, dv = corner >> 1;
          const double weight = (du != 0 ? fu : 1.0 - fu) * (dv != 0 ? fv : 1.0 - fv);
          if (weight == 0.0) continue;
          const int ua = u0 + du * rs, va = v0 + dv * rs;
          const std::size_t a = static_cast<std::size_t>(va) * p.width + static_cast<std::size_t>(ua);
          ok = ua < w && va < h && same_surface(a, i);
          if (ok) {
            sum += weight * gathered[a];
            magnitude += weight * gathered_magnitude[a];
          }
        }
        if (ok) {
          gathered[i] = sum;
          gathered_magnitude[i] = magnitude;
        } else {
          std::tie(gathered[i], gathered_magnitude[i]) = gather(i);
          exact[i] = 1;
        }
      }
    }
  });
  for (std::size_t i = 0; i < n; ++i) {
    gathers_ += exact[i];
    receivers_ += receiver[i];
    if (!receiver[i] || gathered_magnitude[i] == 0.0) continue;
    // The receiver's albedo x emitter, from its amplitude; its own camera leg exp(i pi r / L).
    const double r = p.distance[i];
    const double cos_i = -normal[i].dot(ray[i]);
    const double lit = std::min(max_albedo * emitter, p.amplitude[i] * r * r / cos_i);
    indirect[i] = strength * lit * gathered[i] * std::polar(1.0, std::numbers::pi * r / L);
    indirect_offset[i] = strength * lit * gathered_magnitude[i];
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (indirect_offset[i] == 0.0) continue;
    const double r = p.distance[i];
    const std::complex<double> z = std::polar(static_cast<double>(p.amplitude[i]), kTwoPi * r / L) + indirect[i];
    const double measured = distance_from(z, r, L);
    shift_sum_m_ += std::abs(measured - r);
    ++shifted_;
    p.distance[i] = static_cast<float>(measured);
    p.amplitude[i] = static_cast<float>(std::abs(z));
    p.intensity[i] = static_cast<float>(p.intensity[i] + indirect_offset[i]);
  }
}

nlohmann::json TofMultipath::report() const {
  return {{"frames", frames_},
          {"pixels_with_indirect_light", shifted_},
          {"gathered_exactly_fraction", receivers_ > 0 ? static_cast<double>(gathers_) / static_cast<double>(receivers_) : 0.0},
          {"mean_shift_m", shifted_ > 0 ? shift_sum_m_ / static_cast<double>(shifted_) : 0.0}};
}

// ---- saturation ----

TofSaturation::TofSaturation(const ComponentContext& ctx) : TofErrorModel(ctx) {}

void TofSaturation::apply(TofPlanes& p, const TofFrame&) {
  const double full = full_well_.value();
  const double sbi = sbi_.value();
  for (std::size_t i = 0; i < p.distance.size(); ++i) {
    const double a = p.amplitude[i];
    const double offset = p.intensity[i];
    ++pixels_;
    // The fullest of the four samples holds offset + a, less what the suppression removes of
    // the unmodulated light (offset - a).
    const double peak = offset + a - std::min(std::max(offset - a, 0.0), sbi);
    if (peak <= full) continue;
    ++saturated_;
    p.distance[i] = kNaN;
    p.amplitude[i] = 0.0F;
    p.intensity[i] = static_cast<float>(full);
  }
}

nlohmann::json TofSaturation::report() const {
  return {{"pixels", pixels_},
          {"saturated", saturated_},
          {"saturated_fraction", pixels_ > 0 ? static_cast<double>(saturated_) / static_cast<double>(pixels_) : 0.0}};
}

// ---- wrap-around ----

TofWrapAround::TofWrapAround(const ComponentContext& ctx) : TofErrorModel(ctx) {}

void TofWrapAround::apply(TofPlanes& p, const TofFrame& frame) {
  const double L = frame.unambiguous_range_m();
  for (float& r : p.distance) {
    if (std::isfinite(r)) r = static_cast<float>(r - L * std::floor(r / L));
  }
}

}  // namespace vtb::errors
