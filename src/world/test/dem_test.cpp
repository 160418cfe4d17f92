#include "vtb/world/dem.hpp"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal.h>
#include <gtest/gtest.h>
#include <ogr_srs_api.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "vtb/core/error.hpp"

namespace vtb::world {
namespace {

namespace fs = std::filesystem;

// The Moon DEM of the shared data set: 1024 x 512 Int16, scale 0.5 m, no-data -32768,
// geographic (Moon 2015 sphere, R = 1737400 m), 0.3515625 degrees per pixel.
std::string moon_dem_path() {
  const char* dir = std::getenv("VTB_DATA_DIR");
  if (dir == nullptr || *dir == '\0') return {};
  const fs::path path = fs::path(dir) / "planetary" / "images_moon_dem.tif";
  return fs::exists(path) ? path.string() : std::string{};
}

#define REQUIRE_MOON_DEM(path)                                                           \
  const std::string path = moon_dem_path();                                              \
  if (path.empty()) GTEST_SKIP() << "VTB_DATA_DIR unset or planetary/images_moon_dem.tif missing"

// Raw values measured with `gdallocationinfo -valonly images_moon_dem.tif <col> <row>`.
struct Pixel {
  long col;
  long row;
  double raw;
};
constexpr Pixel kPixels[] = {{512, 256, -1453}, {520, 250, -1621}, {0, 0, -151}, {1023, 511, 387}, {100, 200, 7061}, {700, 300, -1688}};

fs::path temp_dir() {
  const fs::path dir = fs::temp_directory_path() / "vtb_world_dem_test";
  fs::create_directories(dir);
  return dir;
}

TEST(Dem, NativeWindowKeepsPixelValuesTimesScale) {
  REQUIRE_MOON_DEM(path);
  DemOptions config;
  config.path = path;
  config.pixel_window = PixelWindow{500, 240, 32, 24};
  const Dem dem = load_dem(config);
  EXPECT_EQ(dem.summary.raster_width, 1024u);
  EXPECT_EQ(dem.summary.raster_height, 512u);
  EXPECT_EQ(dem.heightfield.nx(), 32u);
  EXPECT_EQ(dem.heightfield.ny(), 24u);
  EXPECT_DOUBLE_EQ(dem.summary.scale, 0.5);
  ASSERT_TRUE(dem.summary.nodata_raw.has_value());
  EXPECT_DOUBLE_EQ(*dem.summary.nodata_raw, -32768.0);
  EXPECT_EQ(dem.summary.nodata_filled, 0u);
  for (const Pixel& p : {kPixels[0], kPixels[1]}) {
    const std::size_t i = static_cast<std::size_t>(p.col - 500);
    const std::size_t j = static_cast<std::size_t>(23 - (p.row - 240));  // grid rows run south to north
    EXPECT_DOUBLE_EQ(dem.heightfield.node(i, j), p.raw * 0.5) << p.col << "," << p.row;
    EXPECT_NEAR(dem.heightfield.height_at(dem.heightfield.node_x(i), dem.heightfield.node_y(j)), p.raw * 0.5, 1e-9);
    // The georeference maps the node back onto the pixel centre.
    const Vec2 lonlat = dem.georeference.to_crs(Vec2(dem.heightfield.node_x(i), dem.heightfield.node_y(j)));
    EXPECT_NEAR(lonlat.x(), -180.0 + (static_cast<double>(p.col) + 0.5) * 0.3515625, 1e-6);
    EXPECT_NEAR(lonlat.y(), 90.0 - (static_cast<double>(p.row) + 0.5) * 0.3515625, 1e-6);
  }
}

TEST(Dem, GeoreferenceIsKept) {
  REQUIRE_MOON_DEM(path);
  DemOptions config;
  config.path = path;
  config.pixel_window = PixelWindow{500, 240, 32, 24};
  const Dem dem = load_dem(config);
  const Georeference& g = dem.georeference;
  EXPECT_NE(g.crs_name.find("Moon"), std::string::npos) << g.crs_name;
  EXPECT_NE(g.crs_wkt.find("1737400"), std::string::npos);
  EXPECT_TRUE(g.geographic);
  EXPECT_NEAR(g.geotransform[0], -180.0 + 500 * 0.3515625, 1e-9);
  EXPECT_NEAR(g.geotransform[1], 0.3515625, 1e-9);
  EXPECT_NEAR(g.geotransform[3], 90.0 - 240 * 0.3515625, 1e-6);
  EXPECT_NEAR(g.geotransform[5], -0.3515625, 1e-9);
  // Metric cell size: 0.3515625 deg on the 1737.4 km sphere, x scaled by cos(latitude of the centre).
  const double metres_per_degree = 1737400.0 * std::numbers::pi / 180.0;
  const double centre_lat = 90.0 - (240 + 12) * 0.3515625;
  EXPECT_NEAR(dem.heightfield.dy(), 0.3515625 * metres_per_degree, 1e-3);
  EXPECT_NEAR(dem.heightfield.dx(), 0.3515625 * metres_per_degree * std::cos(centre_lat * std::numbers::pi / 180.0), 1e-3);
  const Vec2 back = g.to_local(g.to_crs(Vec2(1234.0, -567.0)));
  EXPECT_NEAR(back.x(), 1234.0, 1e-6);
  EXPECT_NEAR(back.y(), -567.0, 1e-6);
}

TEST(Dem, WholeRasterAndCrsWindow) {
  REQUIRE_MOON_DEM(path);
  DemOptions config;
  config.path = path;
  const Dem all = load_dem(config);
  EXPECT_EQ(all.heightfield.nx(), 1024u);
  EXPECT_EQ(all.heightfield.ny(), 512u);
  for (const Pixel& p : kPixels) {
    EXPECT_DOUBLE_EQ(all.heightfield.node(static_cast<std::size_t>(p.col), static_cast<std::size_t>(511 - p.row)), p.raw * 0.5);
  }
  // A window in degrees: lon -4.2 .. 7, lat -6 .. 5.6 holds the pixel centres of columns 500..531, rows 240..273.
  config.crs_window = CrsWindow{-4.2, -6.0, 7.0, 5.6};
  const Dem w = load_dem(config);
  EXPECT_EQ(w.summary.window.x_offset, 500);
  EXPECT_EQ(w.summary.window.y_offset, 240);
  EXPECT_DOUBLE_EQ(w.heightfield.node(12, w.heightfield.ny() - 1 - 16), -1453 * 0.5);
}

TEST(Dem, ResamplesToTheRequestedResolution) {
  REQUIRE_MOON_DEM(path);
  DemOptions config;
  config.path = path;
  config.pixel_window = PixelWindow{500, 240, 32, 24};
  const Dem native = load_dem(config);
  config.resolution_m = 4000.0;
  const Dem fine = load_dem(config);
  EXPECT_TRUE(fine.summary.resampled);
  EXPECT_DOUBLE_EQ(fine.heightfield.dx(), 4000.0);
  EXPECT_DOUBLE_EQ(fine.heightfield.dy(), 4000.0);
  EXPECT_GT(fine.heightfield.nx(), 2u * native.heightfield.nx());
  const auto [lo, hi] = native.heightfield.height_range();
  const auto [flo, fhi] = fine.heightfield.height_range();
  EXPECT_GE(flo, lo - 1e-3);
  EXPECT_LE(fhi, hi + 1e-3);
  // Bilinear resampling of a bilinear surface: close to the native surface in the middle.
  EXPECT_NEAR(fine.heightfield.height_at(0.0, 0.0), native.heightfield.height_at(0.0, 0.0), 0.05 * (hi - lo));
}

TEST(Dem, MissingFileIsInputErrorNamingPathAndReason) {
  DemOptions config;
  config.path = (temp_dir() / "no_such_dem.tif").string();
  try {
    (void)load_dem(config);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(config.path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
}

TEST(Dem, CorruptFileIsInputErrorNamingPath) {
  DemOptions config;
  config.path = (temp_dir() / "corrupt.tif").string();
  {
    std::ofstream out(config.path, std::ios::binary);
    out << "II*\0 this is not really a TIFF file, just bytes";
  }
  try {
    (void)load_dem(config);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(config.path), std::string::npos) << e.what();
  }
}

TEST(Dem, WindowOutsideRasterIsInputError) {
  REQUIRE_MOON_DEM(path);
  DemOptions config;
  config.path = path;
  config.pixel_window = PixelWindow{1000, 10, 64, 64};
  try {
    (void)load_dem(config);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("outside"), std::string::npos) << e.what();
  }
  config.pixel_window.reset();
  config.crs_window = CrsWindow{170.0, 0.0, 190.0, 10.0};
  EXPECT_THROW((void)load_dem(config), InputError);
  config.crs_window.reset();
  config.band = 2;
  EXPECT_THROW((void)load_dem(config), InputError);
}

// A small projected GeoTIFF (UTM 33N, 2 m pixels, Float32, no-data -9999) written with GDAL.
std::string write_projected_tiff(const std::string& name) {
  GDALAllRegister();
  const std::string path = (temp_dir() / name).string();
  GDALDriverH driver = GDALGetDriverByName("GTiff");
  GDALDatasetH ds = GDALCreate(driver, path.c_str(), 6, 5, 1, GDT_Float32, nullptr);
  double gt[6] = {500000.0, 2.0, 0.0, 4000010.0, 0.0, -2.0};
  GDALSetGeoTransform(ds, gt);
  OGRSpatialReferenceH srs = OSRNewSpatialReference(nullptr);
  OSRImportFromEPSG(srs, 32633);
  char* wkt = nullptr;
  OSRExportToWkt(srs, &wkt);
  GDALSetProjection(ds, wkt);
  VSIFree(wkt);
  OSRDestroySpatialReference(srs);
  GDALRasterBandH band = GDALGetRasterBand(ds, 1);
  GDALSetRasterNoDataValue(band, -9999.0);
  GDALSetRasterOffset(band, 100.0);
  std::vector<float> values(30);
  for (int k = 0; k < 30; ++k) values[static_cast<std::size_t>(k)] = static_cast<float>(k);
  values[0] = -9999.0F;   // row 0, col 0 (north-west corner)
  values[14] = -9999.0F;  // row 2, col 2
  values[15] = -9999.0F;  // row 2, col 3
  EXPECT_EQ(GDALRasterIO(band, GF_Write, 0, 0, 6, 5, values.data(), 6, 5, GDT_Float32, 0, 0), CE_None);
  GDALClose(ds);
  return path;
}

TEST(Dem, NoDataFilledByNearestOrValueAndCounted) {
  DemOptions config;
  config.path = write_projected_tiff("projected.tif");
  const Dem dem = load_dem(config);
  EXPECT_EQ(dem.summary.nodata_filled, 3u);
  EXPECT_FALSE(dem.georeference.geographic);
  EXPECT_NE(dem.georeference.crs_name.find("UTM zone 33N"), std::string::npos) << dem.georeference.crs_name;
  EXPECT_DOUBLE_EQ(dem.heightfield.dx(), 2.0);
  EXPECT_DOUBLE_EQ(dem.georeference.metres_per_unit_x, 1.0);
  EXPECT_DOUBLE_EQ(dem.summary.offset, 100.0);
  const Heightfield& hf = dem.heightfield;
  // Valid pixel: row 1, col 4 -> raw 10 + offset 100; grid j = 4 - row.
  EXPECT_DOUBLE_EQ(hf.node(4, 3), 110.0);
  // The north-west hole takes a neighbour's value (raw 1, 6 or 7).
  const double nw = hf.node(0, 4);
  EXPECT_TRUE(nw == 101.0 || nw == 106.0 || nw == 107.0) << nw;
  // The local origin is the raster centre: x 500006, y 4000005.
  const Vec2 centre = dem.georeference.to_crs(Vec2(0.0, 0.0));
  EXPECT_DOUBLE_EQ(centre.x(), 500006.0);
  EXPECT_DOUBLE_EQ(centre.y(), 4000005.0);

  config.nodata_fill = NoDataFill::value;
  config.nodata_value_m = -1.0;
  const Dem filled = load_dem(config);
  EXPECT_DOUBLE_EQ(filled.heightfield.node(0, 4), -1.0);
  EXPECT_DOUBLE_EQ(filled.heightfield.node(2, 2), -1.0);
  EXPECT_DOUBLE_EQ(filled.heightfield.node(3, 2), -1.0);
  EXPECT_EQ(filled.summary.nodata_filled, 3u);
}

TEST(Dem, GeodeticMappingGivesLongitudeLatitudeOfAProjectedCrs) {
  DemOptions config;
  config.path = write_projected_tiff("projected-lonlat.tif");
  const Dem dem = load_dem(config);
  const auto mapping = geodetic_mapping(dem.georeference);
  ASSERT_TRUE(mapping.has_value());
  // Local x = -6 m is easting 500000 m: the central meridian of UTM zone 33, 15 deg E; northing
  // 4000005 m lies at 36.1448 deg N (WGS84).
  const GeodeticPosition g = mapping->to_geodetic(Vec3(-6.0, 0.0, 110.0));
  EXPECT_NEAR(g.longitude_deg, 15.0, 1e-9);
  EXPECT_NEAR(g.latitude_deg, 36.1447631774479, 1e-7);  // gdaltransform -s_srs EPSG:32633 -t_srs EPSG:4326
  EXPECT_DOUBLE_EQ(g.altitude_m, 110.0);
  // East is east: 1 km of easting is about 1 / (111.32 km cos(36.145 deg)) of longitude.
  const GeodeticPosition east = mapping->to_geodetic(Vec3(994.0, 0.0, 0.0));
  EXPECT_NEAR(east.longitude_deg - 15.0, 1000.0 / (111'320.0 * std::cos(36.145 * std::numbers::pi / 180.0)), 2e-4);
  EXPECT_NE(mapping->description.find("UTM zone 33N"), std::string::npos) << mapping->description;
  // No CRS, no mapping.
  EXPECT_FALSE(geodetic_mapping(Georeference{}).has_value());
}

TEST(Dem, ValidateRejectsBadConfigs) {
  DemOptions config;
  EXPECT_THROW(config.validate(), InputError);  // empty path
  config.path = "x.tif";
  config.pixel_window = PixelWindow{0, 0, 1, 10};
  EXPECT_THROW(config.validate(), InputError);
  config.pixel_window = PixelWindow{0, 0, 10, 10};
  config.crs_window = CrsWindow{0, 0, 1, 1};
  EXPECT_THROW(config.validate(), InputError);
  config.crs_window.reset();
  config.resolution_m = -1.0;
  EXPECT_THROW(config.validate(), InputError);
}

}  // namespace
}  // namespace vtb::world
