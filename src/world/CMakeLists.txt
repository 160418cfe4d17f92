find_package(embree 3 REQUIRED)
find_package(GDAL REQUIRED)

vtb_module(world
  SOURCES heightfield.cpp geojson.cpp landmarks.cpp objects.cpp noise.cpp mars.cpp forest.cpp dem.cpp cylinder_geometry.cpp scene.cpp world.cpp world_yaml.cpp
  DEPS vtb::core embree TBB::tbb Eigen3::Eigen yaml-cpp
  PRIVATE_DEPS GDAL::GDAL fmt::fmt nlohmann_json::nlohmann_json)

# The tests write small GeoTIFFs (no-data, projected CRS) through GDAL, so they link it directly.
vtb_unit_test(world_test
  SOURCES test/heightfield_test.cpp test/geojson_test.cpp test/landmarks_test.cpp test/mars_test.cpp test/forest_test.cpp
          test/dem_test.cpp test/scene_test.cpp test/world_test.cpp test/world_yaml_test.cpp
  DEPS vtb::world GDAL::GDAL)
