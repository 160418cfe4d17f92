#include "vtb/world/landmarks.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <charconv>
#include <fstream>
#include <sstream>

#include "vtb/core/error.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/core/suggest.hpp"

namespace vtb::world {

namespace {
constexpr std::array<std::string_view, 7> kClassNames{"none", "terrain", "rock", "crater", "tree", "hill", "clutter"};
constexpr std::string_view kCsvHeader = "id,class,x,y,z,diameter,height,sigma_xy";

enum class Format { csv, geojson };

Format format_of(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".csv") return Format::csv;
  if (ext == ".geojson" || ext == ".json") return Format::geojson;
  throw InputError(fmt::format("landmark catalogue '{}': unknown file extension '{}'", path.string(), ext),
                   std::nullopt, "use .csv or .geojson");
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

double parse_double(std::string_view text, const SourceLocation& where, std::string_view column) {
  text = trim(text);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(value)) {
    throw InputError(fmt::format("column '{}': '{}' is not a finite number", column, text), where);
  }
  return value;
}

std::uint32_t parse_id(std::string_view text, const SourceLocation& where) {
  text = trim(text);
  std::uint32_t value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size()) {
    throw InputError(fmt::format("column 'id': '{}' is not a non-negative integer", text), where);
  }
  return value;
}

void check_landmark(const Landmark& l, const SourceLocation& where) {
  if (l.cls == ObjectClass::none || l.cls == ObjectClass::terrain) {
    throw InputError(fmt::format("landmark {}: class '{}' is not a landmark class", l.id, to_string(l.cls)), where,
                     "use rock, crater, tree, hill or clutter");
  }
  if (l.diameter_m < 0.0 || l.sigma_xy_m < 0.0) {
    throw InputError(fmt::format("landmark {}: diameter and sigma_xy must be >= 0", l.id), where);
  }
}

void add_checked(LandmarkCatalogue& catalogue, const Landmark& l, const SourceLocation& where) {
  check_landmark(l, where);
  if (catalogue.find(l.id) != nullptr) throw InputError(fmt::format("duplicate landmark id {}", l.id), where);
  catalogue.add(l);
}

/// A regular file of bounded size (not a device or FIFO), noted as an input.
std::string read_text(const std::filesystem::path& path) { return read_input_file(path, "landmark catalogue"); }
}  // namespace

std::string_view to_string(ObjectClass c) { return kClassNames.at(static_cast<std::size_t>(c)); }

ObjectClass parse_object_class(std::string_view name) {
  for (std::size_t i = 0; i < kClassNames.size(); ++i) {
    if (kClassNames[i] == name) return static_cast<ObjectClass>(i);
  }
  const std::vector<std::string> known(kClassNames.begin(), kClassNames.end());
  throw InputError(fmt::format("unknown object class '{}'", name), std::nullopt, suggestion_for(name, known));
}

LandmarkCatalogue::LandmarkCatalogue(std::vector<Landmark> landmarks) {
  for (const auto& l : landmarks) add(l);
}

void LandmarkCatalogue::add(const Landmark& landmark) {
  assert(find(landmark.id) == nullptr && "landmark ids must be unique");
  landmarks_.push_back(landmark);
}

const Landmark* LandmarkCatalogue::find(std::uint32_t id) const {
  // Generated catalogues are in id order, so try the direct position first.
  if (!landmarks_.empty()) {
    const std::size_t guess = id >= landmarks_.front().id ? id - landmarks_.front().id : 0;
    if (guess < landmarks_.size() && landmarks_[guess].id == id) return &landmarks_[guess];
  }
  const auto it = std::find_if(landmarks_.begin(), landmarks_.end(), [id](const Landmark& l) { return l.id == id; });
  return it == landmarks_.end() ? nullptr : &*it;
}

std::size_t LandmarkCatalogue::count(ObjectClass cls) const {
  return static_cast<std::size_t>(
      std::count_if(landmarks_.begin(), landmarks_.end(), [cls](const Landmark& l) { return l.cls == cls; }));
}

std::vector<Landmark> LandmarkCatalogue::of_class(ObjectClass cls) const {
  std::vector<Landmark> out;
  std::copy_if(landmarks_.begin(), landmarks_.end(), std::back_inserter(out),
               [cls](const Landmark& l) { return l.cls == cls; });
  return out;
}

std::string catalogue_to_csv(const LandmarkCatalogue& catalogue) {
  std::string text(kCsvHeader);
  text += '\n';
  for (const auto& l : catalogue.landmarks()) {
    text += fmt::format("{},{},{},{},{},{},{},{}\n", l.id, to_string(l.cls), l.position.x(), l.position.y(),
                        l.position.z(), l.diameter_m, l.height_m, l.sigma_xy_m);
  }
  return text;
}

LandmarkCatalogue catalogue_from_csv(std::string_view text, const std::string& source_name) {
  LandmarkCatalogue catalogue;
  int line_no = 0;
  bool header_seen = false;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = trim(text.substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    if (line.empty() || line.front() == '#') continue;
    const SourceLocation where{source_name, line_no, 0};
    if (!header_seen) {
      std::string compact;
      for (char c : line) {
        if (c != ' ' && c != '\t') compact += c;
      }
      if (compact != kCsvHeader) {
        throw InputError(fmt::format("expected the header '{}', got '{}'", kCsvHeader, line), where);
      }
      header_seen = true;
      continue;
    }
    std::array<std::string_view, 8> fields{};
    std::size_t count = 0;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      const std::string_view field = line.substr(start, comma == std::string_view::npos ? line.npos : comma - start);
      if (count < fields.size()) fields[count] = field;
      ++count;
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (count != fields.size()) {
      throw InputError(fmt::format("expected 8 columns ({}), got {}", kCsvHeader, count), where);
    }
    Landmark l;
    l.id = parse_id(fields[0], where);
    try {
      l.cls = parse_object_class(trim(fields[1]));
    } catch (const InputError& e) {
      throw e.located(where);
    }
    l.position = Vec3(parse_double(fields[2], where, "x"), parse_double(fields[3], where, "y"),
                      parse_double(fields[4], where, "z"));
    l.diameter_m = parse_double(fields[5], where, "diameter");
    l.height_m = parse_double(fields[6], where, "height");
    l.sigma_xy_m = parse_double(fields[7], where, "sigma_xy");
    add_checked(catalogue, l, where);
  }
  if (!header_seen) {
    throw InputError("landmark catalogue is empty (no header line)", SourceLocation{source_name, 0, 0},
                     fmt::format("the first line must be '{}'", kCsvHeader));
  }
  return catalogue;
}

std::string catalogue_to_geojson(const LandmarkCatalogue& catalogue, const GeodeticMapping& mapping) {
  std::vector<GeoJsonLandmark> features;
  features.reserve(catalogue.size());
  for (const auto& l : catalogue.landmarks()) {
    features.push_back({l.id, std::string(to_string(l.cls)), l.position, l.diameter_m, l.height_m, l.sigma_xy_m});
  }
  return landmarks_to_geojson(features, mapping);
}

LandmarkCatalogue catalogue_from_geojson(std::string_view text, const std::string& source_name) {
  const SourceLocation file{source_name, 0, 0};
  LandmarkCatalogue catalogue;
  const std::vector<GeoJsonLandmark> features = landmarks_from_geojson(text, source_name);
  for (std::size_t i = 0; i < features.size(); ++i) {
    const GeoJsonLandmark& f = features[i];
    try {
      if (!f.diameter_m) throw InputError("property 'diameter' is missing", file);
      Landmark l;
      l.id = f.id;
      l.cls = parse_object_class(f.landmark_class);
      l.position = f.position_m;
      l.diameter_m = *f.diameter_m;
      l.height_m = f.height_m.value_or(0.0);
      l.sigma_xy_m = f.sigma_xy_m.value_or(0.0);
      add_checked(catalogue, l, file);
    } catch (const InputError& e) {
      throw InputError(fmt::format("feature {}: {}", i, e.message()), file, e.suggestion());
    }
  }
  return catalogue;
}

void write_catalogue(const std::filesystem::path& path, const LandmarkCatalogue& catalogue, const GeodeticMapping& mapping) {
  const Format format = format_of(path);
  const std::string text = format == Format::csv ? catalogue_to_csv(catalogue) : catalogue_to_geojson(catalogue, mapping);
  write_output_file(path, text, "landmark catalogue");
}

LandmarkCatalogue read_catalogue(const std::filesystem::path& path) {
  const Format format = format_of(path);
  const std::string text = read_text(path);
  return format == Format::csv ? catalogue_from_csv(text, path.string()) : catalogue_from_geojson(text, path.string());
}

}  // namespace vtb::world
