#include "vtb/localization/landmark_map.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "vtb/core/error.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/core/output_path.hpp"

namespace vtb::localization {
namespace {

constexpr std::array<std::string_view, 8> kColumns = {"id", "class", "x", "y", "z", "diameter", "height", "sigma_xy"};

std::string format_double(double v) {
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), v);
  return std::string(buffer.data(), result.ptr);
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

// Splits one CSV line; fields may be double-quoted ("" inside quotes is a quote).
std::vector<std::string> split_csv(std::string_view line, const SourceLocation& where) {
  std::vector<std::string> fields;
  std::string field;
  bool quoted = false;
  bool was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          field.push_back('"');
          ++i;
        } else {
          quoted = false;
        }
      } else {
        field.push_back(c);
      }
    } else if (c == '"') {
      quoted = true;
      was_quoted = true;
    } else if (c == ',') {
      fields.push_back(was_quoted ? field : std::string(trim(field)));
      field.clear();
      was_quoted = false;
    } else {
      field.push_back(c);
    }
  }
  if (quoted) throw InputError("unterminated quoted field", where);
  fields.push_back(was_quoted ? field : std::string(trim(field)));
  return fields;
}

double parse_number(const std::string& text, std::string_view column, const SourceLocation& where) {
  double value = 0.0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (!text.empty() && *begin == '+') ++begin;
  const auto result = std::from_chars(begin, end, value);
  if (text.empty() || result.ec != std::errc() || result.ptr != end) {
    throw InputError(fmt::format("column '{}': '{}' is not a number", column, text), where);
  }
  if (!std::isfinite(value)) {
    throw InputError(fmt::format("column '{}': value '{}' is not finite", column, text), where);
  }
  return value;
}

std::uint32_t parse_id(const std::string& text, const SourceLocation& where) {
  std::uint32_t value = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || result.ec != std::errc() || result.ptr != text.data() + text.size()) {
    throw InputError(fmt::format("column 'id': '{}' is not a non-negative 32-bit integer", text), where);
  }
  return value;
}

/// A regular file of bounded size (not a device or FIFO), noted as an input.
std::string read_file(const std::filesystem::path& path) { return read_input_file(path, "landmark map file"); }

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

ClassId LandmarkMap::intern_class(std::string_view class_name) {
  if (class_name.empty()) throw InputError("landmark class name is empty");
  if (auto existing = find_class(class_name)) return *existing;
  if (class_names_.size() >= std::numeric_limits<ClassId>::max()) throw InputError("too many landmark classes");
  class_names_.emplace_back(class_name);
  return static_cast<ClassId>(class_names_.size() - 1);
}

std::optional<ClassId> LandmarkMap::find_class(std::string_view class_name) const {
  for (std::size_t i = 0; i < class_names_.size(); ++i) {
    if (class_names_[i] == class_name) return static_cast<ClassId>(i);
  }
  return std::nullopt;
}

const std::string& LandmarkMap::class_name(ClassId id) const { return class_names_.at(id); }

void LandmarkMap::add(std::uint32_t id, std::string_view class_name, double x, double y, double z, double diameter,
                      double height, double sigma_xy) {
  if (class_name.empty()) throw InputError(fmt::format("landmark {}: class name is empty", id));
  const Landmark l{id, 0, x, y, z, diameter, height, sigma_xy};
  check(l);  // before interning, so that a rejected landmark leaves no class behind
  Landmark interned = l;
  interned.class_id = intern_class(class_name);
  add(interned);
}

void LandmarkMap::check(const Landmark& l) const {
  const std::array<std::pair<std::string_view, double>, 6> values = {
      {{"x", l.x}, {"y", l.y}, {"z", l.z}, {"diameter", l.diameter}, {"height", l.height}, {"sigma_xy", l.sigma_xy}}};
  for (const auto& [name, v] : values) {
    if (!std::isfinite(v)) throw InputError(fmt::format("landmark {}: {} is not finite ({})", l.id, name, v));
  }
  if (l.diameter < 0.0) throw InputError(fmt::format("landmark {}: diameter {} < 0", l.id, l.diameter));
  if (l.height < 0.0) throw InputError(fmt::format("landmark {}: height {} < 0", l.id, l.height));
  if (l.sigma_xy < 0.0) throw InputError(fmt::format("landmark {}: sigma_xy {} < 0", l.id, l.sigma_xy));
  if (index_of_id_.count(l.id) != 0)
    throw InputError(fmt::format("duplicate landmark id {}", l.id), std::nullopt, "landmark ids must be unique");
}

void LandmarkMap::add(const Landmark& l) {
  if (l.class_id >= class_names_.size())
    throw InputError(fmt::format("landmark {}: class id {} was not interned in this map", l.id, l.class_id));
  check(l);
  index_of_id_.emplace(l.id, landmarks_.size());
  landmarks_.push_back(l);
}

std::size_t LandmarkMap::count(ClassId class_id) const {
  return static_cast<std::size_t>(
      std::count_if(landmarks_.begin(), landmarks_.end(), [&](const Landmark& l) { return l.class_id == class_id; }));
}

std::optional<std::size_t> LandmarkMap::find(std::uint32_t id) const {
  const auto it = index_of_id_.find(id);
  if (it == index_of_id_.end()) return std::nullopt;
  return it->second;
}

bool operator==(const LandmarkMap& a, const LandmarkMap& b) {
  if (a.landmarks_.size() != b.landmarks_.size()) return false;
  for (std::size_t i = 0; i < a.landmarks_.size(); ++i) {
    Landmark la = a.landmarks_[i];
    Landmark lb = b.landmarks_[i];
    if (a.class_name(la.class_id) != b.class_name(lb.class_id)) return false;
    la.class_id = lb.class_id = 0;
    if (!(la == lb)) return false;
  }
  return true;
}

// --- CSV ----------------------------------------------------------------------------------------

LandmarkMap LandmarkMap::from_csv(std::string_view text, const std::string& source_name) {
  LandmarkMap map;
  std::array<int, kColumns.size()> column_of{};  // field index of each known column
  column_of.fill(-1);
  bool have_header = false;
  std::size_t field_count = 0;
  int line_number = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view raw = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    const std::string_view line = trim(raw);
    if (line.empty() || line.front() == '#') {
      if (end == text.size()) break;
      continue;
    }
    const SourceLocation where{source_name, line_number};
    const auto fields = split_csv(line, where);
    if (!have_header) {
      for (std::size_t i = 0; i < fields.size(); ++i) {
        const auto it = std::find(kColumns.begin(), kColumns.end(), fields[i]);
        if (it == kColumns.end()) {
          throw InputError(fmt::format("unknown column '{}' in the header", fields[i]), where,
                           "expected the columns id,class,x,y,z,diameter,height,sigma_xy");
        }
        auto& slot = column_of[static_cast<std::size_t>(it - kColumns.begin())];
        if (slot >= 0) throw InputError(fmt::format("column '{}' appears twice in the header", fields[i]), where);
        slot = static_cast<int>(i);
      }
      for (std::size_t c = 0; c < kColumns.size(); ++c) {
        if (column_of[c] < 0) {
          throw InputError(fmt::format("the header has no '{}' column", kColumns[c]), where,
                           "expected the columns id,class,x,y,z,diameter,height,sigma_xy");
        }
      }
      field_count = fields.size();
      have_header = true;
      continue;
    }
    if (fields.size() != field_count) {
      throw InputError(fmt::format("expected {} fields, found {}", field_count, fields.size()), where);
    }
    auto field = [&](std::size_t column) -> const std::string& {
      return fields[static_cast<std::size_t>(column_of[column])];
    };
    try {
      const std::uint32_t id = parse_id(field(0), where);
      const std::string& cls = field(1);
      if (cls.empty()) throw InputError("column 'class' is empty", where);
      std::array<double, 6> v{};
      for (std::size_t c = 2; c < kColumns.size(); ++c) v[c - 2] = parse_number(field(c), kColumns[c], where);
      map.add(id, cls, v[0], v[1], v[2], v[3], v[4], v[5]);
    } catch (const InputError& e) {
      throw e.located(where);
    }
    if (end == text.size()) break;
  }
  if (!have_header) throw InputError("the file is empty (no header line)", SourceLocation{source_name});
  return map;
}

std::string LandmarkMap::to_csv() const {
  std::string out = "id,class,x,y,z,diameter,height,sigma_xy\n";
  for (const auto& l : landmarks_) {
    std::string cls = class_name(l.class_id);
    if (cls.find_first_of(",\"#") != std::string::npos || trim(cls) != cls) {
      std::string quoted = "\"";
      for (char c : cls) {
        if (c == '"') quoted += '"';
        quoted += c;
      }
      cls = quoted + "\"";
    }
    out += fmt::format("{},{},{},{},{},{},{},{}\n", l.id, cls, format_double(l.x), format_double(l.y),
                       format_double(l.z), format_double(l.diameter), format_double(l.height),
                       format_double(l.sigma_xy));
  }
  return out;
}

// --- GeoJSON ------------------------------------------------------------------------------------

LandmarkMap LandmarkMap::from_geojson(std::string_view text, const std::string& source_name) {
  const SourceLocation file{source_name};
  LandmarkMap map;
  const std::vector<world::GeoJsonLandmark> features = world::landmarks_from_geojson(text, source_name);
  for (std::size_t i = 0; i < features.size(); ++i) {
    const world::GeoJsonLandmark& f = features[i];
    try {
      if (!f.sigma_xy_m) throw InputError("property 'sigma_xy' is missing");
      map.add(f.id, f.landmark_class, f.position_m.x(), f.position_m.y(), f.position_m.z(), f.diameter_m.value_or(0.0),
              f.height_m.value_or(0.0), *f.sigma_xy_m);
    } catch (const InputError& e) {
      throw InputError(fmt::format("feature {}: {}", i, e.message()), file);
    }
  }
  return map;
}

std::string LandmarkMap::to_geojson(const world::GeodeticMapping& mapping) const {
  std::vector<world::GeoJsonLandmark> features;
  features.reserve(landmarks_.size());
  for (const auto& l : landmarks_) {
    features.push_back({l.id, std::string(class_name(l.class_id)), Vec3(l.x, l.y, l.z), l.diameter, l.height, l.sigma_xy});
  }
  return world::landmarks_to_geojson(features, mapping);
}

// --- Files --------------------------------------------------------------------------------------

LandmarkMap LandmarkMap::read(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext != ".csv" && ext != ".geojson" && ext != ".json") {
    throw InputError(fmt::format("unknown landmark map extension '{}'", ext), SourceLocation{path.string()},
                     "use .csv, .geojson or .json");
  }
  const std::string text = read_file(path);
  return ext == ".csv" ? from_csv(text, path.string()) : from_geojson(text, path.string());
}

void LandmarkMap::write(const std::filesystem::path& path, const world::GeodeticMapping& mapping) const {
  const std::string ext = lower_extension(path);
  if (ext != ".csv" && ext != ".geojson" && ext != ".json") {
    throw InputError(fmt::format("unknown landmark map extension '{}'", ext), SourceLocation{path.string()},
                     "use .csv, .geojson or .json");
  }
  write_output_file(path, ext == ".csv" ? to_csv() : to_geojson(mapping), "landmark map");
}

}  // namespace vtb::localization
