#include "vtb/world/dem.hpp"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal.h>
#include <ogr_srs_api.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <numbers>
#include <string>
#include <system_error>
#include <vector>

#include "internal.hpp"

namespace vtb::world {

std::optional<GeodeticMapping> geodetic_mapping(const Georeference& geo) {
  if (geo.crs_wkt.empty()) return std::nullopt;
  if (geo.geographic) {
    return GeodeticMapping{[geo](const Vec3& p) {
                             const Vec2 lon_lat = geo.to_crs(p.head<2>());
                             return GeodeticPosition{lon_lat.y(), lon_lat.x(), p.z()};
                           },
                           fmt::format("longitude/latitude of the DEM's CRS, {}", geo.crs_name)};
  }
  const std::shared_ptr<void> projected(OSRNewSpatialReference(geo.crs_wkt.c_str()), OSRDestroySpatialReference);
  if (!projected) throw InputError(fmt::format("the DEM's CRS '{}' cannot be read by OGR", geo.crs_name));
  const std::shared_ptr<void> geographic(OSRCloneGeogCS(projected.get()), OSRDestroySpatialReference);
  if (!geographic) throw InputError(fmt::format("the DEM's CRS '{}' has no geographic CRS", geo.crs_name));
  OSRSetAxisMappingStrategy(projected.get(), OAMS_TRADITIONAL_GIS_ORDER);
  OSRSetAxisMappingStrategy(geographic.get(), OAMS_TRADITIONAL_GIS_ORDER);  // x = longitude
  const std::shared_ptr<void> transform(OCTNewCoordinateTransformation(projected.get(), geographic.get()),
                                        OCTDestroyCoordinateTransformation);
  if (!transform) throw InputError(fmt::format("OGR cannot map the DEM's CRS '{}' to longitude/latitude", geo.crs_name));
  const char* geographic_name = OSRGetName(geographic.get());
  return GeodeticMapping{[geo, transform](const Vec3& p) {
                           const Vec2 crs = geo.to_crs(p.head<2>());
                           double x = crs.x();
                           double y = crs.y();
                           if (!OCTTransform(transform.get(), 1, &x, &y, nullptr)) {
                             throw RuntimeError(fmt::format("OGR could not map ({}, {}) to longitude/latitude", crs.x(), crs.y()));
                           }
                           return GeodeticPosition{y, x, p.z()};
                         },
                         fmt::format("the DEM's CRS, {}, mapped to {}", geo.crs_name,
                                     geographic_name != nullptr ? geographic_name : "its geographic CRS")};
}

void DemOptions::validate() const {
  if (path.empty()) throw InputError("dem.path is empty", std::nullopt, "give the path of a GDAL-readable raster");
  if (band < 1) throw InputError(fmt::format("dem.band = {} must be >= 1 (bands are 1-based)", band));
  if (pixel_window && crs_window) {
    throw InputError("dem: give either pixel_window or crs_window, not both");
  }
  if (pixel_window && (pixel_window->width < 2 || pixel_window->height < 2)) {
    throw InputError(fmt::format("dem.pixel_window is {}x{} pixels; it must be at least 2x2", pixel_window->width,
                                 pixel_window->height));
  }
  if (crs_window && !(crs_window->max_x > crs_window->min_x && crs_window->max_y > crs_window->min_y)) {
    throw InputError("dem.crs_window is empty: it needs max_x > min_x and max_y > min_y");
  }
  detail::require(resolution_m >= 0.0 && std::isfinite(resolution_m), "dem.resolution_m", resolution_m,
                  ">= 0 (0 keeps the native pixel grid)");
  detail::require(std::isfinite(nodata_value_m), "dem.nodata_value_m", nodata_value_m, "finite");
  try {
    ground.validate();
  } catch (const InputError& e) {
    throw InputError("dem: " + e.message(), e.where(), e.suggestion());
  }
}

namespace {

void register_gdal() {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
}

// Silences GDAL's stderr printing for the scope; the last message stays available.
class QuietGdal {
 public:
  QuietGdal() {
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~QuietGdal() { CPLPopErrorHandler(); }
  QuietGdal(const QuietGdal&) = delete;
  QuietGdal& operator=(const QuietGdal&) = delete;
};

std::string gdal_reason() {
  const char* message = CPLGetLastErrorMsg();
  return (message != nullptr && *message != '\0') ? std::string(message) : std::string("no reason given by GDAL");
}

struct DatasetCloser {
  void operator()(void* ds) const {
    if (ds != nullptr) GDALClose(ds);
  }
};

GDALRIOResampleAlg to_gdal(DemResampling r) {
  switch (r) {
    case DemResampling::nearest: return GRIORA_NearestNeighbour;
    case DemResampling::bilinear: return GRIORA_Bilinear;
    case DemResampling::cubic: return GRIORA_Cubic;
    case DemResampling::average: return GRIORA_Average;
  }
  return GRIORA_Bilinear;
}

using Dataset = std::unique_ptr<void, DatasetCloser>;

Dataset open_dataset(const std::string& path) {
  Dataset dataset(GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY | GDAL_OF_VERBOSE_ERROR, nullptr,
                             nullptr, nullptr));
  if (!dataset) {
    std::string reason = gdal_reason();
    std::error_code ec;
    if (!std::filesystem::exists(path, ec) && reason.find("No such file") == std::string::npos) {
      reason = "No such file or directory; " + reason;
    }
    throw InputError(fmt::format("cannot open DEM '{}': {}", path, reason), std::nullopt,
                     "check that the file exists and is a raster GDAL can read (GeoTIFF, PDS, VRT...)");
  }
  return dataset;
}

GDALRasterBandH open_band(GDALDatasetH ds, const DemOptions& config) {
  const int band_count = GDALGetRasterCount(ds);
  if (config.band > band_count) {
    throw InputError(
        fmt::format("DEM '{}' has {} band(s); dem.band = {} does not exist", config.path, band_count, config.band));
  }
  return GDALGetRasterBand(ds, config.band);
}

/// The raster's geotransform (pixels as metres, north up, when it has none); throws unless it is
/// north up with a usable pixel size.
std::array<double, 6> north_up_geotransform(GDALDatasetH ds, int raster_h, const std::string& path) {
  std::array<double, 6> gt{0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
  const bool has_gt = GDALGetGeoTransform(ds, gt.data()) == CE_None;
  if (!has_gt) gt = {0.0, 1.0, 0.0, static_cast<double>(raster_h), 0.0, -1.0};  // pixels as metres, north up
  if (gt[2] != 0.0 || gt[4] != 0.0) {
    throw InputError(fmt::format("DEM '{}' has a rotated geotransform, which is not supported", path), std::nullopt,
                     "warp it to a north-up grid first (gdalwarp)");
  }
  if (!(gt[1] > 0.0) || gt[5] == 0.0) {
    throw InputError(fmt::format("DEM '{}' has an unsupported pixel size ({}, {})", path, gt[1], gt[5]));
  }
  return gt;
}

/// What the CRS says about metric scale.
struct CrsUnits {
  double semi_major_m = 0.0;  // of the body's ellipsoid (0: unknown)
  double linear_units = 1.0;  // metres per unit of a projected CRS
};

/// The CRS name, WKT and kind (into `geo`) and the metric scale of its units.
CrsUnits read_crs(GDALDatasetH ds, Georeference& geo, const std::string& path) {
  CrsUnits units;
  const char* wkt = GDALGetProjectionRef(ds);
  if (wkt != nullptr && *wkt != '\0') {
    geo.crs_wkt = wkt;
    OGRSpatialReferenceH srs = OSRNewSpatialReference(wkt);
    if (srs != nullptr) {
      const char* name = OSRGetName(srs);
      geo.crs_name = name != nullptr ? name : "";
      geo.geographic = OSRIsGeographic(srs) != 0;
      OGRErr err = OGRERR_NONE;
      units.semi_major_m = OSRGetSemiMajor(srs, &err);
      if (err != OGRERR_NONE) units.semi_major_m = 0.0;
      if (!geo.geographic) units.linear_units = OSRGetLinearUnits(srs, nullptr);
      OSRDestroySpatialReference(srs);
    }
  }
  if (geo.geographic && !(units.semi_major_m > 0.0)) {
    throw InputError(fmt::format("DEM '{}': geographic CRS without a usable ellipsoid ({})", path, geo.crs_name));
  }
  return units;
}

/// The source window in pixels: the whole raster, the pixel window, or the pixels whose centres
/// lie inside the CRS window.
PixelWindow source_window(const DemOptions& config, const std::array<double, 6>& gt, int raster_w, int raster_h) {
  const std::string& path = config.path;
  PixelWindow window{0, 0, raster_w, raster_h};
  auto outside = [&](const std::string& what) {
    return InputError(fmt::format("DEM '{}': {} lies outside the raster ({} x {} pixels, x {} .. {}, y {} .. {} in CRS units)",
                                  path, what, raster_w, raster_h, gt[0], gt[0] + gt[1] * raster_w,
                                  std::min(gt[3], gt[3] + gt[5] * raster_h), std::max(gt[3], gt[3] + gt[5] * raster_h)),
                      std::nullopt, "choose a window inside the raster");
  };
  if (config.pixel_window) {
    window = *config.pixel_window;
    if (window.x_offset < 0 || window.y_offset < 0 || window.x_offset + window.width > raster_w ||
        window.y_offset + window.height > raster_h) {
      throw outside(fmt::format("pixel window (x {} .. {}, y {} .. {})", window.x_offset,
                                window.x_offset + window.width - 1, window.y_offset, window.y_offset + window.height - 1));
    }
  } else if (config.crs_window) {
    const CrsWindow& w = *config.crs_window;
    // Pixels whose centres lie inside the window.
    const double px0 = (w.min_x - gt[0]) / gt[1];
    const double px1 = (w.max_x - gt[0]) / gt[1];
    const double pya = (w.min_y - gt[3]) / gt[5];
    const double pyb = (w.max_y - gt[3]) / gt[5];
    const double py0 = std::min(pya, pyb);
    const double py1 = std::max(pya, pyb);
    const auto what = fmt::format("CRS window (x {} .. {}, y {} .. {})", w.min_x, w.max_x, w.min_y, w.max_y);
    if (px0 < -1e-9 || py0 < -1e-9 || px1 > raster_w + 1e-9 || py1 > raster_h + 1e-9) throw outside(what);
    const auto c0 = static_cast<long>(std::ceil(px0 - 0.5));
    const auto c1 = static_cast<long>(std::floor(px1 - 0.5));
    const auto r0 = static_cast<long>(std::ceil(py0 - 0.5));
    const auto r1 = static_cast<long>(std::floor(py1 - 0.5));
    window = {std::max(0L, c0), std::max(0L, r0), std::min<long>(raster_w - 1, c1) - std::max(0L, c0) + 1,
              std::min<long>(raster_h - 1, r1) - std::max(0L, r0) + 1};
    if (window.width < 2 || window.height < 2) {
      throw InputError(fmt::format("DEM '{}': {} covers fewer than 2x2 pixel centres", path, what), std::nullopt,
                       "make the window larger");
    }
  }
  return window;
}

/// The local origin (the window's centre) and the metres per CRS unit: projected CRS units times
/// their linear unit; geographic degrees on the sphere of the body's semi-major axis, with the
/// longitude scale at the window's centre latitude.
void set_metric_scale(Georeference& geo, const CrsUnits& units, const std::array<double, 6>& gt,
                      const PixelWindow& window, const std::string& path) {
  const double centre_x = gt[0] + gt[1] * (static_cast<double>(window.x_offset) + 0.5 * static_cast<double>(window.width));
  const double centre_y = gt[3] + gt[5] * (static_cast<double>(window.y_offset) + 0.5 * static_cast<double>(window.height));
  if (geo.geographic) {
    const double metres_per_degree = units.semi_major_m * std::numbers::pi / 180.0;
    geo.metres_per_unit_y = metres_per_degree;
    geo.metres_per_unit_x = metres_per_degree * std::cos(centre_y * std::numbers::pi / 180.0);
    if (!(geo.metres_per_unit_x > 1e-9)) {
      throw InputError(fmt::format("DEM '{}': the window is centred on a pole, which a local projection cannot map", path));
    }
  } else {
    geo.metres_per_unit_x = units.linear_units;
    geo.metres_per_unit_y = units.linear_units;
  }
  geo.origin_crs_x = centre_x;
  geo.origin_crs_y = centre_y;
}

/// The output grid and the source rectangle (in fractional pixels) it samples.
struct Sampling {
  std::size_t nx = 0;
  std::size_t ny = 0;
  double src_x = 0.0;
  double src_y = 0.0;
  double src_w = 0.0;
  double src_h = 0.0;
  bool resampled = false;
};

/// Native pixels, or square cells of resolution_m over the same centre.
Sampling output_grid(const DemOptions& config, const PixelWindow& window, double pixel_w_m, double pixel_h_m) {
  const std::string& path = config.path;
  Sampling s;
  s.nx = static_cast<std::size_t>(window.width);
  s.ny = static_cast<std::size_t>(window.height);
  s.src_x = static_cast<double>(window.x_offset);
  s.src_y = static_cast<double>(window.y_offset);
  s.src_w = static_cast<double>(window.width);
  s.src_h = static_cast<double>(window.height);
  if (config.resolution_m > 0.0) {
    const double width_m = s.src_w * pixel_w_m;
    const double height_m = s.src_h * pixel_h_m;
    const double rx = std::floor(width_m / config.resolution_m);
    const double ry = std::floor(height_m / config.resolution_m);
    if (rx < 2.0 || ry < 2.0) {
      throw InputError(fmt::format("DEM '{}': the window ({:.1f} x {:.1f} m) is smaller than 2x2 cells of {} m", path,
                                   width_m, height_m, config.resolution_m),
                       std::nullopt, "use a finer dem.resolution_m or a larger window");
    }
    if (rx * ry > 64e6) {
      throw InputError(fmt::format("DEM '{}': resampling to {} m gives {} x {} nodes (more than 64e6)", path,
                                   config.resolution_m, rx, ry),
                       std::nullopt, "use a coarser dem.resolution_m or a smaller window");
    }
    s.nx = static_cast<std::size_t>(rx);
    s.ny = static_cast<std::size_t>(ry);
    const double new_w = static_cast<double>(s.nx) * config.resolution_m / pixel_w_m;
    const double new_h = static_cast<double>(s.ny) * config.resolution_m / pixel_h_m;
    s.src_x += 0.5 * (s.src_w - new_w);
    s.src_y += 0.5 * (s.src_h - new_h);
    s.src_w = new_w;
    s.src_h = new_h;
    s.resampled = true;
  }
  return s;
}

/// The band's values on the output grid (GDAL resamples when the grid differs from the window).
std::vector<double> read_band(GDALRasterBandH band, const Sampling& s, const PixelWindow& window, int raster_w,
                              int raster_h, const DemOptions& config) {
  std::vector<double> raw(s.nx * s.ny);
  GDALRasterIOExtraArg extra;
  INIT_RASTERIO_EXTRA_ARG(extra);
  extra.eResampleAlg = to_gdal(config.resampling);
  int x_off = static_cast<int>(window.x_offset);
  int y_off = static_cast<int>(window.y_offset);
  int x_size = static_cast<int>(window.width);
  int y_size = static_cast<int>(window.height);
  if (s.resampled) {
    extra.bFloatingPointWindowValidity = TRUE;
    extra.dfXOff = s.src_x;
    extra.dfYOff = s.src_y;
    extra.dfXSize = s.src_w;
    extra.dfYSize = s.src_h;
    x_off = static_cast<int>(std::floor(s.src_x));
    y_off = static_cast<int>(std::floor(s.src_y));
    x_size = std::min(static_cast<int>(std::lround(s.src_w)), raster_w - x_off);
    y_size = std::min(static_cast<int>(std::lround(s.src_h)), raster_h - y_off);
    x_size = std::max(1, x_size);
    y_size = std::max(1, y_size);
  }
  CPLErrorReset();
  if (GDALRasterIOEx(band, GF_Read, x_off, y_off, x_size, y_size, raw.data(), static_cast<int>(s.nx),
                     static_cast<int>(s.ny), GDT_Float64, 0, 0, &extra) != CE_None) {
    throw InputError(fmt::format("cannot read DEM '{}' (band {}): {}", config.path, config.band, gdal_reason()),
                     std::nullopt, "the file may be truncated or corrupt");
  }
  return raw;
}

/// The band's scale, offset and no-data value (the configured one wins) into `summary`.
void read_band_scaling(GDALRasterBandH band, const DemOptions& config, DemSummary& summary) {
  int has_scale = 0;
  int has_offset = 0;
  int has_nodata = 0;
  const double scale = GDALGetRasterScale(band, &has_scale);
  const double offset = GDALGetRasterOffset(band, &has_offset);
  const double band_nodata = GDALGetRasterNoDataValue(band, &has_nodata);
  summary.scale = has_scale != 0 ? scale : 1.0;
  summary.offset = has_offset != 0 ? offset : 0.0;
  if (config.nodata_raw) {
    summary.nodata_raw = config.nodata_raw;
  } else if (has_nodata != 0) {
    summary.nodata_raw = band_nodata;
  }
}

/// Stores the scaled values in the heightfield; returns which nodes had data. Raster rows run
/// north to south when `north_up` (gt[5] < 0); grid rows run south to north.
std::vector<std::uint8_t> store_heights(const std::vector<double>& raw, bool north_up, const DemSummary& summary,
                                        Heightfield& hf) {
  const std::size_t nx = hf.nx();
  const std::size_t ny = hf.ny();
  std::vector<std::uint8_t> valid(nx * ny, 0);
  for (std::size_t row = 0; row < ny; ++row) {
    const std::size_t j = north_up ? ny - 1 - row : row;
    for (std::size_t i = 0; i < nx; ++i) {
      const double v = raw[row * nx + i];
      const bool is_nodata = std::isnan(v) || (summary.nodata_raw && v == *summary.nodata_raw);
      if (is_nodata) continue;
      hf.node(i, j) = static_cast<float>(v * summary.scale + summary.offset);
      valid[j * nx + i] = 1;
    }
  }
  return valid;
}

/// Multi-source breadth-first fill from the valid nodes (8-connected): each hole takes the value
/// of the valid node that reaches it first.
void fill_from_nearest(std::vector<std::uint8_t>& valid, Heightfield& hf) {
  const std::size_t nx = hf.nx();
  const std::size_t ny = hf.ny();
  std::deque<std::size_t> queue;
  for (std::size_t k = 0; k < valid.size(); ++k) {
    if (valid[k] != 0) queue.push_back(k);
  }
  while (!queue.empty()) {
    const std::size_t k = queue.front();
    queue.pop_front();
    const std::size_t i = k % nx;
    const std::size_t j = k / nx;
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        if (di == 0 && dj == 0) continue;
        const auto ii = static_cast<long>(i) + di;
        const auto jj = static_cast<long>(j) + dj;
        if (ii < 0 || jj < 0 || ii >= static_cast<long>(nx) || jj >= static_cast<long>(ny)) continue;
        const std::size_t kk = static_cast<std::size_t>(jj) * nx + static_cast<std::size_t>(ii);
        if (valid[kk] != 0) continue;
        valid[kk] = 1;
        hf.heights()[kk] = hf.heights()[k];
        queue.push_back(kk);
      }
    }
  }
}

/// Fills the nodes without data as config.nodata_fill says; returns how many there were.
std::size_t fill_nodata(std::vector<std::uint8_t>& valid, const DemOptions& config, Heightfield& hf) {
  const auto valid_count = static_cast<std::size_t>(std::count(valid.begin(), valid.end(), std::uint8_t{1}));
  const std::size_t missing = valid.size() - valid_count;
  if (missing == 0) return 0;
  if (config.nodata_fill == NoDataFill::value) {
    for (std::size_t k = 0; k < valid.size(); ++k) {
      if (valid[k] == 0) hf.heights()[k] = static_cast<float>(config.nodata_value_m);
    }
  } else {
    if (valid_count == 0) {
      throw InputError(fmt::format("DEM '{}': the window holds no valid elevation (all no-data)", config.path),
                       std::nullopt, "choose another window, or set nodata_fill to 'value'");
    }
    fill_from_nearest(valid, hf);
  }
  return missing;
}

}  // namespace

Dem load_dem(const DemOptions& config) {
  config.validate();
  const detail::Stopwatch watch;
  register_gdal();
  const QuietGdal quiet;
  const std::string& path = config.path;
  const Dataset dataset = open_dataset(path);
  GDALDatasetH ds = dataset.get();
  const int raster_w = GDALGetRasterXSize(ds);
  const int raster_h = GDALGetRasterYSize(ds);
  GDALRasterBandH band = open_band(ds, config);

  Dem dem;
  DemSummary& summary = dem.summary;
  Georeference& geo = dem.georeference;
  summary.raster_width = static_cast<std::size_t>(raster_w);
  summary.raster_height = static_cast<std::size_t>(raster_h);
  const std::array<double, 6> gt = north_up_geotransform(ds, raster_h, path);
  const CrsUnits units = read_crs(ds, geo, path);
  const PixelWindow window = source_window(config, gt, raster_w, raster_h);
  summary.window = window;
  set_metric_scale(geo, units, gt, window, path);

  const double pixel_w_m = gt[1] * geo.metres_per_unit_x;
  const double pixel_h_m = std::abs(gt[5]) * geo.metres_per_unit_y;
  const Sampling sampling = output_grid(config, window, pixel_w_m, pixel_h_m);
  const std::size_t nx = sampling.nx;
  const std::size_t ny = sampling.ny;
  const double dx_m = sampling.src_w * pixel_w_m / static_cast<double>(nx);
  const double dy_m = sampling.src_h * pixel_h_m / static_cast<double>(ny);
  summary.resampled = sampling.resampled;
  summary.nx = nx;
  summary.ny = ny;
  summary.dx_m = dx_m;
  summary.dy_m = dy_m;
  geo.geotransform = {gt[0] + gt[1] * sampling.src_x, gt[1] * sampling.src_w / static_cast<double>(nx), 0.0,
                      gt[3] + gt[5] * sampling.src_y, 0.0, gt[5] * sampling.src_h / static_cast<double>(ny)};

  const std::vector<double> raw = read_band(band, sampling, window, raster_w, raster_h, config);
  read_band_scaling(band, config, summary);
  dem.heightfield = Heightfield(-0.5 * dx_m * static_cast<double>(nx - 1), -0.5 * dy_m * static_cast<double>(ny - 1),
                                dx_m, dy_m, nx, ny);
  std::vector<std::uint8_t> valid = store_heights(raw, gt[5] < 0.0, summary, dem.heightfield);
  summary.nodata_filled = fill_nodata(valid, config, dem.heightfield);
  const auto [lo, hi] = dem.heightfield.height_range();
  summary.min_elevation_m = lo;
  summary.max_elevation_m = hi;
  summary.load_s = watch.seconds();
  return dem;
}

}  // namespace vtb::world
