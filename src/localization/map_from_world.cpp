#include "vtb/localization/map_from_world.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "vtb/core/excerpt.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/random.hpp"
#include "vtb/world/world.hpp"
#include "vtb/world/world_yaml.hpp"

namespace vtb::localization {

namespace {

void check_class_name(const std::string& name, const std::string& field) {
  try {
    (void)world::parse_object_class(name);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", field, e.message()), std::nullopt, e.suggestion());
  }
}

void check_range(double value, double lo, double hi, const std::string& field) {
  if (!std::isfinite(value) || value < lo || value > hi) {
    throw InputError(fmt::format("{} must be in [{}, {}], got {}", field, lo, hi, value));
  }
}

// A size with the relative error applied, kept positive (a sign flip would make no sense).
double perturbed_size(double size_m, double relative_noise) {
  if (size_m <= 0.0) return size_m;  // 0 = unknown stays unknown
  return size_m * std::max(0.05, 1.0 + relative_noise);
}

}  // namespace

double MapFromWorldOptions::sigma_for(const std::string& class_name) const {
  const auto it = sigma_m_per_class.find(class_name);
  return it == sigma_m_per_class.end() ? sigma_m : it->second;
}

double MapFromWorldOptions::min_size_for(const std::string& class_name) const {
  const auto it = min_size_m_per_class.find(class_name);
  return it == min_size_m_per_class.end() ? min_size_m : it->second;
}

void MapFromWorldOptions::validate() const {
  if (classes.empty()) throw InputError("classes must name at least one landmark class (tree, rock, crater, hill, clutter)");
  for (std::size_t i = 0; i < classes.size(); ++i) {
    check_class_name(classes[i], "classes");
    if (classes[i] == "terrain" || classes[i] == "none") {
      throw InputError(fmt::format("classes: {} is not a landmark class", quote_excerpt(classes[i])), std::nullopt,
                       "use tree, rock, crater, hill or clutter");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (classes[j] == classes[i]) throw InputError(fmt::format("classes: '{}' is listed twice", classes[i]));
    }
  }
  check_range(sigma_m, 0.0, 1e3, "sigma_m");
  for (const auto& [name, sigma] : sigma_m_per_class) {
    check_class_name(name, "sigma_m_per_class");
    check_range(sigma, 0.0, 1e3, "sigma_m_per_class." + name);
  }
  check_range(omission_rate, 0.0, 1.0, "omission_rate");
  check_range(commission_rate, 0.0, 0.9, "commission_rate");
  check_range(size_error, 0.0, 10.0, "size_error");
  check_range(min_size_m, 0.0, 1e4, "min_size_m");
  for (const auto& [name, size] : min_size_m_per_class) {
    check_class_name(name, "min_size_m_per_class");
    check_range(size, 0.0, 1e4, "min_size_m_per_class." + name);
  }
  check_range(confusion_rate, 0.0, 1.0, "confusion_rate");
}

MapFromWorldResult map_from_catalogue(const world::LandmarkCatalogue& catalogue, const world::Extents2& area,
                                      const MapFromWorldOptions& config,
                                      const std::function<double(double, double)>& ground_height_m) {
  config.validate();
  if (config.commission_rate > 0.0 && !(area.width() > 0.0 && area.height() > 0.0)) {
    throw InputError("commission_rate > 0 needs a mapped area of non-zero size");
  }
  const RandomStream root(config.seed);
  RandomStream omission_rng = root.fork("omission");
  RandomStream confusion_rng = root.fork("confusion");
  RandomStream noise_rng = root.fork("position_noise");
  RandomStream size_rng = root.fork("size_error");
  RandomStream commission_rng = root.fork("commission");

  MapFromWorldResult result;
  LandmarkMap& map = result.map;
  MapFromWorldSummary& summary = result.summary;
  summary.area_m2 = area.area();

  // Class table in config order; map classes are interned up front so that the map's class ids
  // follow the config's order.
  std::vector<world::ObjectClass> included;
  for (const auto& name : config.classes) {
    included.push_back(world::parse_object_class(name));
    summary.classes.push_back(MapClassSummary{.class_name = name});
  }
  const auto slot_of = [&](world::ObjectClass c) -> std::ptrdiff_t {
    const auto it = std::find(included.begin(), included.end(), c);
    return it == included.end() ? -1 : it - included.begin();
  };
  // Included classes present in the world: the candidates for class confusion.
  std::vector<std::size_t> present;
  for (std::size_t k = 0; k < included.size(); ++k) {
    if (catalogue.count(included[k]) > 0) present.push_back(k);
  }
  std::vector<ClassId> class_ids;
  for (const auto& name : config.classes) class_ids.push_back(map.intern_class(name));

  std::uint32_t max_id = 0;
  std::vector<double> squared_error_sum(included.size(), 0.0);
  // Mapped true landmarks per (mapped) class: the size pool for false landmarks.
  std::vector<std::vector<std::pair<double, double>>> true_sizes(included.size());
  for (const world::Landmark& lm : catalogue.landmarks()) {
    max_id = std::max(max_id, lm.id);
    const std::ptrdiff_t slot = slot_of(lm.cls);
    if (slot < 0) continue;
    const auto k = static_cast<std::size_t>(slot);
    MapClassSummary& s = summary.classes[k];
    ++s.in_world;
    // Every landmark draws all its numbers, used or not (see the header).
    const double u_omit = omission_rng.uniform();
    const double u_confuse = confusion_rng.uniform();
    const std::uint64_t confuse_pick = present.size() > 1 ? confusion_rng.uniform_index(present.size() - 1) : 0;
    const double nx = noise_rng.normal();
    const double ny = noise_rng.normal();
    const double nd = size_rng.normal();
    const double nh = size_rng.normal();
    if (lm.diameter_m < config.min_size_for(s.class_name)) {
      ++s.too_small;
      continue;
    }
    if (u_omit < config.omission_rate) {
      ++s.omitted;
      continue;
    }
    std::size_t mapped_slot = k;
    if (present.size() > 1 && u_confuse < config.confusion_rate) {
      // The confuse_pick-th present class other than this one.
      std::size_t n = 0;
      for (const std::size_t p : present) {
        if (p == k) continue;
        if (n++ == confuse_pick) mapped_slot = p;
      }
      ++s.relabelled;
    }
    const double sigma = config.sigma_for(s.class_name);
    const double x = lm.position.x() + sigma * nx;
    const double y = lm.position.y() + sigma * ny;
    const double diameter = perturbed_size(lm.diameter_m, config.size_error * nd);
    const double height = perturbed_size(lm.height_m, config.size_error * nh);
    map.add(Landmark{.id = lm.id, .class_id = class_ids[mapped_slot], .x = x, .y = y, .z = lm.position.z(),
                     .diameter = diameter, .height = height, .sigma_xy = sigma});
    ++s.mapped;
    ++summary.classes[mapped_slot].in_map;
    squared_error_sum[k] += (x - lm.position.x()) * (x - lm.position.x()) + (y - lm.position.y()) * (y - lm.position.y());
    true_sizes[mapped_slot].emplace_back(lm.diameter_m, lm.height_m);
  }
  for (std::size_t k = 0; k < included.size(); ++k) {
    MapClassSummary& s = summary.classes[k];
    if (s.mapped > 0) s.position_rms_m = std::sqrt(squared_error_sum[k] / static_cast<double>(s.mapped));
  }

  // False landmarks, class by class, so that they are ~commission_rate of the class's entries.
  std::uint32_t next_id = max_id;
  for (std::size_t k = 0; k < included.size(); ++k) {
    MapClassSummary& s = summary.classes[k];
    RandomStream rng = commission_rng.fork(s.class_name);
    const double mean = config.commission_rate / (1.0 - config.commission_rate) * static_cast<double>(s.in_map);
    const std::uint64_t n = mean > 0.0 ? rng.poisson(mean) : 0;
    const auto& pool = true_sizes[k];
    for (std::uint64_t i = 0; i < n && !pool.empty(); ++i) {
      if (next_id == std::numeric_limits<std::uint32_t>::max()) throw InputError("too many landmarks for 32-bit ids");
      const double x = rng.uniform(area.min_x, area.max_x);
      const double y = rng.uniform(area.min_y, area.max_y);
      const auto& [d, h] = pool[rng.uniform_index(pool.size())];
      const double nd = rng.normal();
      const double nh = rng.normal();
      const double z = ground_height_m ? ground_height_m(x, y) : 0.0;
      map.add(Landmark{.id = ++next_id, .class_id = class_ids[k], .x = x, .y = y, .z = z,
                       .diameter = perturbed_size(d, config.size_error * nd),
                       .height = perturbed_size(h, config.size_error * nh), .sigma_xy = config.sigma_for(s.class_name)});
      ++s.false_added;
      ++s.in_map;
      ++summary.false_landmarks;
    }
  }
  summary.landmarks = map.size();
  return result;
}

MapFromWorldResult map_from_world(const world::World& world, const MapFromWorldOptions& config) {
  return map_from_catalogue(world.catalogue(), world.extents(), config,
                            [&world](double x, double y) { return world.height_at(x, y); });
}

void read_map_from_world_options(const YAML::Node& block, const std::string& file, const std::string& path,
                                MapFromWorldOptions& config) {
  world::YamlMap m(block, file, path);
  if (const YAML::Node classes = m.node("classes")) {
    if (!classes.IsSequence() || classes.size() == 0) {
      m.fail("classes", fmt::format("'{}' must be a list of class names, e.g. [tree, rock]", m.field("classes")));
    }
    config.classes.clear();
    for (const auto& c : classes) {
      if (!c.IsScalar()) throw InputError(fmt::format("'{}' entries must be class names", m.field("classes")), world::yaml_location(c, file));
      try {
        check_class_name(c.Scalar(), m.field("classes"));
      } catch (const InputError& e) {
        throw e.located(world::yaml_location(c, file));
      }
      config.classes.push_back(c.Scalar());
    }
  }
  m.get("sigma_m", config.sigma_m);
  m.get("omission_rate", config.omission_rate);
  m.get("commission_rate", config.commission_rate);
  m.get("size_error", config.size_error);
  m.get("min_size_m", config.min_size_m);
  m.get("confusion_rate", config.confusion_rate);
  std::size_t seed = config.seed;
  m.get("seed", seed);
  config.seed = seed;
  for (const char* key : {"sigma_m_per_class", "min_size_m_per_class"}) {
    auto& target = std::string_view(key) == "sigma_m_per_class" ? config.sigma_m_per_class : config.min_size_m_per_class;
    if (!m.has(key)) continue;
    world::YamlMap per_class = m.map(key);
    const YAML::Node node = m.node(key);
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string name = it->first.as<std::string>();
      try {
        check_class_name(name, per_class.path());
      } catch (const InputError& e) {
        throw e.located(world::yaml_location(it->first, file));
      }
      double value = config.sigma_m;
      per_class.get(name, value);
      target[name] = value;
    }
  }
  m.finish();
  try {
    config.validate();
  } catch (const InputError& e) {
    // Place the error at the field it names when there is one.
    std::string key = e.message().substr(0, e.message().find_first_of(" :."));
    throw InputError(fmt::format("{}.{}", path, e.message()), m.where(key), e.suggestion());
  }
}

}  // namespace vtb::localization
