#pragma once
// Real digital elevation models through GDAL. The loaded grid is put into a local metric frame
// whose origin is the centre of the loaded window (x east, y north, metres); the Georeference maps
// between that frame and the raster's CRS. Geographic CRSs (degrees) are mapped with a local
// equirectangular projection at the window's centre latitude on the body's sphere (semi-major axis).

#include <array>
#include <cstddef>
#include <optional>
#include <string>

#include "vtb/core/geometry.hpp"
#include "vtb/world/geojson.hpp"
#include "vtb/world/heightfield.hpp"

namespace vtb::world {

/// A window in raster pixels (column/row of the upper-left pixel, size in pixels).
struct PixelWindow {
  long x_offset = 0;
  long y_offset = 0;
  long width = 0;
  long height = 0;
};

/// A window in the raster's CRS units (e.g. degrees or metres): [min_x, max_x] x [min_y, max_y].
struct CrsWindow {
  double min_x = 0.0;
  double min_y = 0.0;
  double max_x = 0.0;
  double max_y = 0.0;
};

enum class DemResampling { nearest, bilinear, cubic, average };
enum class NoDataFill { nearest, value };

struct DemOptions {
  std::string path;                        // GDAL-readable raster (GeoTIFF, PDS, VRT...)
  int band = 1;                            // 1-based band index
  std::optional<PixelWindow> pixel_window; // window in pixels; default (neither window): whole raster
  std::optional<CrsWindow> crs_window;     // window in CRS coordinates (at most one of the two)
  double resolution_m = 0.0;               // 0: keep the native pixel grid; > 0: resample to square cells
  DemResampling resampling = DemResampling::bilinear;  // used when resampling
  NoDataFill nodata_fill = NoDataFill::nearest;  // no-data nodes: nearest valid node, or nodata_value_m
  double nodata_value_m = 0.0;             // elevation used when nodata_fill == value
  std::optional<double> nodata_raw;        // overrides the band's no-data value (raw units)
  Material ground{"ground", 0.20, 0.30};   // material of every cell

  /// Throws vtb::InputError (empty path, band < 1, both windows, empty window, resolution < 0).
  void validate() const;
};

struct Georeference {
  std::string crs_name;      // e.g. "Moon (2015) - Sphere / Ocentric"; empty when the raster has none
  std::string crs_wkt;       // full WKT of the CRS
  bool geographic = false;   // CRS in degrees (mapped by a local equirectangular projection)
  std::array<double, 6> geotransform{};  // GDAL geotransform of the *loaded grid* (pixel corners)
  double origin_crs_x = 0.0; // CRS coordinates of the local origin (0, 0)
  double origin_crs_y = 0.0;
  double metres_per_unit_x = 1.0;  // local metres per CRS unit along x and y
  double metres_per_unit_y = 1.0;

  [[nodiscard]] Vec2 to_crs(const Vec2& p_local_m) const {
    return {origin_crs_x + p_local_m.x() / metres_per_unit_x, origin_crs_y + p_local_m.y() / metres_per_unit_y};
  }
  [[nodiscard]] Vec2 to_local(const Vec2& p_crs) const {
    return {(p_crs.x() - origin_crs_x) * metres_per_unit_x, (p_crs.y() - origin_crs_y) * metres_per_unit_y};
  }
};

/// Longitude/latitude (and altitude = z) of local positions through the raster's CRS: a
/// geographic CRS directly, a projected one through OGR to its geographic CRS. nullopt when the
/// raster has no CRS.
[[nodiscard]] std::optional<GeodeticMapping> geodetic_mapping(const Georeference& georeference);

struct DemSummary {
  std::size_t raster_width = 0;    // full raster size (pixels)
  std::size_t raster_height = 0;
  PixelWindow window;              // source window actually read (pixels)
  std::size_t nx = 0;              // loaded grid size (nodes)
  std::size_t ny = 0;
  double dx_m = 0.0;               // loaded grid spacing
  double dy_m = 0.0;
  bool resampled = false;
  double scale = 1.0;              // band scale and offset applied: elevation = raw * scale + offset
  double offset = 0.0;
  std::optional<double> nodata_raw;  // no-data value in effect (raw units)
  std::size_t nodata_filled = 0;   // nodes that had no data and were filled
  double min_elevation_m = 0.0;
  double max_elevation_m = 0.0;
  double load_s = 0.0;
};

struct Dem {
  Heightfield heightfield;
  Georeference georeference;
  DemSummary summary;
};

/// Loads a DEM window. A missing or unreadable file, a bad band, or a window outside the raster
/// throws vtb::InputError naming the path and the reason (GDAL's message where GDAL failed).
[[nodiscard]] Dem load_dem(const DemOptions& config);

}  // namespace vtb::world
