#include "vtb/world/world_yaml.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "vtb/core/excerpt.hpp"
#include "vtb/core/suggest.hpp"

namespace vtb::world {

SourceLocation yaml_location(const YAML::Node& node, const std::string& file) {
  const YAML::Mark mark = node.Mark();
  if (mark.is_null()) return SourceLocation{file, 0, 0};
  return SourceLocation{file, mark.line + 1, mark.column + 1};
}

YamlMap::YamlMap(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {
  if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap()) {
    throw InputError(fmt::format("'{}' must be a mapping (key: value)", path_), yaml_location(node_, file_));
  }
}

bool YamlMap::has(const std::string& key) {
  if (std::find(known_.begin(), known_.end(), key) == known_.end()) known_.push_back(key);
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

YAML::Node YamlMap::node(const std::string& key) {
  if (!has(key)) return YAML::Node(YAML::NodeType::Undefined);
  return node_[key];
}

SourceLocation YamlMap::where() const { return yaml_location(node_, file_); }

SourceLocation YamlMap::where(const std::string& key) const {
  if (node_.IsMap() && node_[key].IsDefined()) return yaml_location(node_[key], file_);
  return where();
}

void YamlMap::fail(const std::string& key, const std::string& message, std::string suggestion) const {
  throw InputError(message, where(key), std::move(suggestion));
}

namespace {

template <class T>
T convert(const YamlMap& map, const YAML::Node& value, const std::string& key, const char* what) {
  if (!value.IsScalar()) map.fail(key, fmt::format("'{}' must be {}", map.field(key), what));
  try {
    return value.as<T>();
  } catch (const YAML::Exception&) {
    map.fail(key, fmt::format("'{}' must be {}, got {}", map.field(key), what, quote_excerpt(value.Scalar())));
  }
}

}  // namespace

void YamlMap::get(const std::string& key, double& value) {
  if (const auto v = node(key)) {
    value = convert<double>(*this, v, key, "a number");
    if (!std::isfinite(value)) fail(key, fmt::format("'{}' must be a finite number", field(key)));
  }
}
void YamlMap::get(const std::string& key, int& value) {
  if (const auto v = node(key)) value = convert<int>(*this, v, key, "an integer");
}
void YamlMap::get(const std::string& key, long& value) {
  if (const auto v = node(key)) value = convert<long>(*this, v, key, "an integer");
}
void YamlMap::get(const std::string& key, std::size_t& value) {
  if (const auto v = node(key)) {
    const long long n = convert<long long>(*this, v, key, "a non-negative integer");
    if (n < 0) fail(key, fmt::format("'{}' must be a non-negative integer, got {}", field(key), n));
    value = static_cast<std::size_t>(n);
  }
}
void YamlMap::get(const std::string& key, bool& value) {
  if (const auto v = node(key)) value = convert<bool>(*this, v, key, "true or false");
}
void YamlMap::get(const std::string& key, std::string& value) {
  if (const auto v = node(key)) value = convert<std::string>(*this, v, key, "a string");
}

YamlMap YamlMap::map(const std::string& key) { return YamlMap(node(key), file_, field(key)); }

void YamlMap::finish() const {
  if (!node_.IsMap()) return;
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    if (std::find(known_.begin(), known_.end(), key) == known_.end()) {
      throw InputError(fmt::format("unknown key {} in '{}'", quote_excerpt(key), path_), yaml_location(it->first, file_),
                       suggestion_for(key, known_));
    }
  }
}

Vec2 yaml_vec2(const YAML::Node& node, const std::string& file, const std::string& what) {
  auto bad = [&]() -> Vec2 {
    throw InputError(fmt::format("'{}' must be a point [x, y] in metres", what), yaml_location(node, file));
  };
  try {
    if (node.IsSequence() && node.size() == 2) return {node[0].as<double>(), node[1].as<double>()};
    if (node.IsMap() && node["x"] && node["y"] && node.size() == 2) return {node["x"].as<double>(), node["y"].as<double>()};
  } catch (const YAML::Exception&) {
    return bad();
  }
  return bad();
}

namespace {

void read_material(YamlMap m, Material& material) {
  m.get("name", material.name);
  m.get("albedo", material.albedo);
  m.get("reflectivity", material.reflectivity);
  m.finish();
}

void read_relief(YamlMap m, FractalReliefOptions& r) {
  m.get("amplitude_m", r.amplitude_m);
  m.get("wavelength_m", r.wavelength_m);
  m.get("octaves", r.octaves);
  m.get("hurst", r.hurst);
  m.finish();
}

void read_flat(YamlMap m, FlatOptions& f) {
  m.get("size_x_m", f.size_x_m);
  m.get("size_y_m", f.size_y_m);
  m.get("resolution_m", f.resolution_m);
  m.get("height_m", f.height_m);
  read_material(m.map("ground"), f.ground);
  m.finish();
}

void read_mars(YamlMap m, MarsTerrainOptions& c) {
  m.get("size_x_m", c.size_x_m);
  m.get("size_y_m", c.size_y_m);
  m.get("resolution_m", c.resolution_m);
  read_relief(m.map("relief"), c.relief);
  {
    YamlMap h = m.map("hills");
    h.get("count", c.hills.count);
    h.get("height_min_m", c.hills.height_min_m);
    h.get("height_max_m", c.hills.height_max_m);
    h.get("width_min_m", c.hills.width_min_m);
    h.get("width_max_m", c.hills.width_max_m);
    h.finish();
  }
  {
    YamlMap k = m.map("craters");
    k.get("density_per_m2", c.craters.density_per_m2);
    k.get("min_diameter_m", c.craters.min_diameter_m);
    k.get("max_diameter_m", c.craters.max_diameter_m);
    k.get("sfd_exponent", c.craters.sfd_exponent);
    k.get("depth_ratio", c.craters.depth_ratio);
    k.get("rim_height_ratio", c.craters.rim_height_ratio);
    k.get("ejecta_extent", c.craters.ejecta_extent);
    k.get("min_freshness", c.craters.min_freshness);
    k.finish();
  }
  {
    YamlMap r = m.map("rocks");
    r.get("k", c.rocks.k);
    r.get("min_diameter_m", c.rocks.min_diameter_m);
    r.get("max_diameter_m", c.rocks.max_diameter_m);
    r.get("height_ratio", c.rocks.height_ratio);
    r.get("burial_min", c.rocks.burial_min);
    r.get("burial_max", c.rocks.burial_max);
    r.get("elongation_max", c.rocks.elongation_max);
    r.get("irregularity", c.rocks.irregularity);
    r.finish();
  }
  read_material(m.map("regolith"), c.regolith);
  read_material(m.map("rock"), c.rock);
  m.finish();
}

void read_forest(YamlMap m, ForestOptions& c) {
  m.get("size_x_m", c.size_x_m);
  m.get("size_y_m", c.size_y_m);
  m.get("resolution_m", c.resolution_m);
  read_relief(m.map("ground"), c.ground);
  m.get("mean_spacing_m", c.mean_spacing_m);
  m.get("jitter", c.jitter);
  m.get("edge_margin_m", c.edge_margin_m);
  if (const auto d = m.node("dbh_distribution")) {
    const std::string name = d.IsScalar() ? d.Scalar() : "";
    if (name == "uniform") {
      c.dbh_distribution = DiameterDistribution::uniform;
    } else if (name == "lognormal") {
      c.dbh_distribution = DiameterDistribution::lognormal;
    } else {
      m.fail("dbh_distribution", fmt::format("unknown diameter distribution {}", quote_excerpt(name)),
             suggestion_for(name, {"uniform", "lognormal"}));
    }
  }
  m.get("dbh_min_m", c.dbh_min_m);
  m.get("dbh_max_m", c.dbh_max_m);
  m.get("dbh_median_m", c.dbh_median_m);
  m.get("dbh_sigma_log", c.dbh_sigma_log);
  m.get("trunk_height_min_m", c.trunk_height_min_m);
  m.get("trunk_height_max_m", c.trunk_height_max_m);
  m.get("taper", c.taper);
  m.get("clutter_density_per_m2", c.clutter_density_per_m2);
  m.get("stump_fraction", c.stump_fraction);
  m.get("clutter_min_size_m", c.clutter_min_size_m);
  m.get("clutter_max_size_m", c.clutter_max_size_m);
  read_material(m.map("ground_material"), c.ground_material);
  read_material(m.map("bark"), c.bark);
  read_material(m.map("vegetation"), c.vegetation);
  m.finish();
}

template <class E>
E read_enum(YamlMap& m, const std::string& key, E value, const std::vector<std::pair<std::string, E>>& names) {
  const auto v = m.node(key);
  if (!v) return value;
  const std::string text = v.IsScalar() ? v.Scalar() : "";
  std::vector<std::string> known;
  for (const auto& [name, e] : names) {
    if (name == text) return e;
    known.push_back(name);
  }
  m.fail(key, fmt::format("'{}' cannot be {}", m.field(key), quote_excerpt(text)), suggestion_for(text, known));
}

void read_dem(YamlMap m, DemOptions& c, const std::filesystem::path& base_dir) {
  m.get("path", c.path);
  if (!c.path.empty() && std::filesystem::path(c.path).is_relative() && !base_dir.empty()) {
    c.path = (base_dir / c.path).lexically_normal().string();
  }
  m.get("band", c.band);
  if (m.has("pixel_window")) {
    YamlMap w = m.map("pixel_window");
    PixelWindow p;
    w.get("x_offset", p.x_offset);
    w.get("y_offset", p.y_offset);
    w.get("width", p.width);
    w.get("height", p.height);
    w.finish();
    c.pixel_window = p;
  }
  if (m.has("crs_window")) {
    YamlMap w = m.map("crs_window");
    CrsWindow cw;
    w.get("min_x", cw.min_x);
    w.get("min_y", cw.min_y);
    w.get("max_x", cw.max_x);
    w.get("max_y", cw.max_y);
    w.finish();
    c.crs_window = cw;
  }
  m.get("resolution_m", c.resolution_m);
  c.resampling = read_enum<DemResampling>(m, "resampling", c.resampling,
                                          {{"nearest", DemResampling::nearest},
                                           {"bilinear", DemResampling::bilinear},
                                           {"cubic", DemResampling::cubic},
                                           {"average", DemResampling::average}});
  c.nodata_fill = read_enum<NoDataFill>(m, "nodata_fill", c.nodata_fill,
                                        {{"nearest", NoDataFill::nearest}, {"value", NoDataFill::value}});
  m.get("nodata_value_m", c.nodata_value_m);
  if (m.has("nodata_raw")) {
    double raw = 0.0;
    m.get("nodata_raw", raw);
    c.nodata_raw = raw;
  }
  read_material(m.map("ground"), c.ground);
  m.finish();
}

void read_scene(YamlMap m, SceneOptions& c) {
  m.get("robust", c.robust);
  m.get("high_quality_bvh", c.high_quality_bvh);
  m.get("terrain_as_grid", c.terrain_as_grid);
  m.get("parallel_min_rays", c.parallel_min_rays);
  m.get("grain_rays", c.grain_rays);
  m.finish();
}

// The YAML node a validation message is about: messages start with the field path
// ("mars.rocks.k = 2 must be ..."), which mirrors the section's keys.
YAML::Node node_for_message(const YAML::Node& section, const std::string& message) {
  std::string path = message.substr(0, message.find_first_of(" :"));
  YAML::Node best = section;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t dot = path.find('.', begin);
    const std::string key = path.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin);
    if (key.empty() || !best.IsMap() || !best[key]) break;
    best = best[key];
    if (dot == std::string::npos) break;
    begin = dot + 1;
  }
  return best;
}

}  // namespace

WorldSection parse_world_section(const YAML::Node& section, const std::string& file,
                                 const std::filesystem::path& base_dir) {
  WorldSection spec;
  YamlMap m(section, file, "world");
  if (!section.IsMap()) throw InputError("the 'world' section must be a mapping (key: value)", m.where());
  if (const auto g = m.node("generator")) {
    const std::string name = g.IsScalar() ? g.Scalar() : "";
    try {
      spec.config.generator = parse_terrain_generator(name);
    } catch (const InputError& e) {
      throw e.located(yaml_location(g, file));
    }
  } else {
    throw InputError("the 'world' section needs a 'generator' (flat, mars, forest or dem)", m.where(),
                     "e.g. 'generator: mars'");
  }
  read_flat(m.map("flat"), spec.config.flat);
  read_mars(m.map("mars"), spec.config.mars);
  read_forest(m.map("forest"), spec.config.forest);
  read_dem(m.map("dem"), spec.config.dem, base_dir);
  read_scene(m.map("scene"), spec.config.scene);
  if (m.has("sun")) {
    YamlMap sun = m.map("sun");
    Sun value;
    sun.get("azimuth_rad", value.azimuth_rad);
    sun.get("elevation_rad", value.elevation_rad);
    sun.finish();
    spec.config.sun = value;
  }
  if (const auto clearings = m.node("clearings")) {
    if (!clearings.IsSequence()) m.fail("clearings", "'world.clearings' must be a list of {from, to, width_m}");
    for (const auto& entry : clearings) {
      YamlMap c(entry, file, "world.clearings[]");
      Clearing clearing;
      clearing.where = c.where();
      if (!c.has("from") || !c.has("to")) {
        throw InputError("a clearing needs 'from' and 'to' points [x, y]", c.where());
      }
      clearing.from = yaml_vec2(c.node("from"), file, "from");
      clearing.to = yaml_vec2(c.node("to"), file, "to");
      c.get("width_m", clearing.width_m);
      if (!(clearing.width_m > 0.0)) c.fail("width_m", "'width_m' of a clearing must be > 0");
      c.finish();
      spec.clearings.push_back(clearing);
    }
  }
  m.finish();
  try {
    spec.config.validate();
  } catch (const InputError& e) {
    if (e.where()) throw;
    throw e.located(yaml_location(node_for_message(section, e.message()), file));
  }
  return spec;
}

namespace {

double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

}  // namespace

std::size_t apply_clearings(const std::vector<Clearing>& clearings, WorldContent& content) {
  if (clearings.empty()) return 0;
  auto inside = [&](const Vec2& p, double radius) {
    for (const auto& c : clearings) {
      if (distance_to_segment(p, c.from, c.to) < 0.5 * c.width_m + radius) return true;
    }
    return false;
  };
  std::vector<std::uint32_t> removed;
  ObjectSet kept;
  for (const auto& cyl : content.objects.cylinders) {
    if (inside(cyl.axis_xy, std::max(cyl.radius_base, cyl.radius_top))) {
      removed.push_back(cyl.id);
    } else {
      kept.add_cylinder(cyl);
    }
  }
  for (const auto& mesh : content.objects.meshes) {
    const Vec2 centre(mesh.shape.centre.x(), mesh.shape.centre.y());
    if (inside(centre, std::max(mesh.shape.semi_axes.x(), mesh.shape.semi_axes.y()))) {
      removed.push_back(mesh.id);
    } else {
      kept.add_blob(mesh.id, mesh.cls, mesh.material, mesh.shape);
    }
  }
  if (removed.empty()) return 0;
  std::sort(removed.begin(), removed.end());
  std::vector<Landmark> landmarks;
  for (const auto& l : content.catalogue.landmarks()) {
    if (!std::binary_search(removed.begin(), removed.end(), l.id)) landmarks.push_back(l);
  }
  content.objects = std::move(kept);
  content.catalogue = LandmarkCatalogue(std::move(landmarks));
  return removed.size();
}

World build_world(const WorldSection& spec, std::uint64_t scenario_seed, const YAML::Node& section,
                  const std::string& file) {
  const RandomStream rng(derive_seed(scenario_seed, "world"));
  try {
    const bool has_objects =
        spec.config.generator == TerrainGenerator::mars || spec.config.generator == TerrainGenerator::forest;
    if (spec.clearings.empty() || !has_objects) return World::build(spec.config, rng);
    // Same streams as World::build, then the clearings, then the scene.
    spec.config.validate();
    WorldContent content = spec.config.generator == TerrainGenerator::mars
                               ? generate_mars(spec.config.mars, rng.fork("mars")).content
                               : generate_forest(spec.config.forest, rng.fork("forest")).content;
    apply_clearings(spec.clearings, content);
    return World(std::move(content), spec.config.scene);
  } catch (const InputError& e) {
    if (e.where()) throw;
    // DEM problems (missing file, window outside the raster) belong to the dem block's window or path.
    YAML::Node at = node_for_message(section, e.message());
    if (spec.config.generator == TerrainGenerator::dem && section["dem"]) {
      const YAML::Node dem = section["dem"];
      const std::string& msg = e.message();
      if (msg.find("window") != std::string::npos || msg.find("outside") != std::string::npos) {
        if (dem["pixel_window"]) at = dem["pixel_window"];
        else if (dem["crs_window"]) at = dem["crs_window"];
        else at = dem;
      } else if (dem["path"]) {
        at = dem["path"];
      } else {
        at = dem;
      }
    }
    throw e.located(yaml_location(at, file));
  }
}

}  // namespace vtb::world
