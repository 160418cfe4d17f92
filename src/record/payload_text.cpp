#include "vtb/record/payload_text.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>

#include "vtb/core/base64.hpp"
#include "vtb/core/error.hpp"
#include "vtb/record/json_text.hpp"

namespace vtb::record {

using nlohmann::json;

// ---- vtb.LaserScan -------------------------------------------------------------------------------

void append_laser_scan_text(const LaserScan& v, std::string& out) {
  using json_text::append_array;
  using json_text::append_number;
  out += "{\"range_min_m\":";
  append_number(out, v.range_min_m);
  out += ",\"range_max_m\":";
  append_number(out, v.range_max_m);
  // A scanner's beam directions repeat from scan to scan: their text is cached (per thread).
  thread_local json_text::FloatArrayTextCache azimuth_text;
  thread_local json_text::FloatArrayTextCache elevation_text;
  out += ",\"azimuth_rad\":";
  azimuth_text.append(out, v.azimuth_rad);
  out += ",\"elevation_rad\":";
  elevation_text.append(out, v.elevation_rad);
  out += ",\"range_m\":";
  append_array(out, v.range_m);
  out += ",\"reflectivity\":";
  append_array(out, v.reflectivity);
  out += ",\"incidence_rad\":";
  append_array(out, v.incidence_rad);
  out += ",\"object_id\":";
  json_text::append_uint_array(out, v.object_id);
  // The classes are single digits, written in place: room for all of them, then trimmed.
  constexpr std::string_view kClasses = ",\"hit_class\":[";
  const std::size_t start = out.size();
  out.resize(start + kClasses.size() + 2 + v.hit_class.size() * 2);
  char* const begin = out.data() + start;
  char* p = std::copy(kClasses.begin(), kClasses.end(), begin);
  for (std::size_t i = 0; i < v.hit_class.size(); ++i) {
    if (i > 0) *p++ = ',';
    *p++ = static_cast<char>('0' + static_cast<int>(v.hit_class[i]));
  }
  *p++ = ']';
  *p++ = '}';
  out.resize(start + static_cast<std::size_t>(p - begin));
}

LaserScan parse_laser_scan_text(std::string_view text) {
  json_text::Scanner in(text);
  LaserScan s;
  bool seen[9] = {};
  const auto floats = [&](std::vector<float>& v, float null_value) {
    v.reserve(1024);
    in.float_array(null_value, [&](float x) { v.push_back(x); });
  };
  in.expect('{');
  std::string_view key;
  while (in.next_key(key)) {
    if (key == "range_min_m") s.range_min_m = in.number_float(0.0F), seen[0] = true;
    else if (key == "range_max_m") s.range_max_m = in.number_float(0.0F), seen[1] = true;
    else if (key == "azimuth_rad") floats(s.azimuth_rad, 0.0F), seen[2] = true;
    else if (key == "elevation_rad") floats(s.elevation_rad, 0.0F), seen[3] = true;
    else if (key == "range_m") floats(s.range_m, LaserScan::kNoReturn), seen[4] = true;
    else if (key == "reflectivity") floats(s.reflectivity, 0.0F), seen[5] = true;
    else if (key == "incidence_rad") floats(s.incidence_rad, 0.0F), seen[6] = true;
    else if (key == "object_id") {
      in.array(0.0, [&](double x) {
        if (!(x >= 0.0 && x <= 4294967295.0) || x != std::floor(x)) throw InputError("LaserScan 'object_id' entries must be unsigned integers");
        s.object_id.push_back(static_cast<std::uint32_t>(x));
      });
      seen[7] = true;
    } else if (key == "hit_class") {
      in.array(0.0, [&](double x) {
        if (!(x >= 0.0 && x <= static_cast<double>(HitClass::kOther)) || x != std::floor(x)) {
          throw InputError("LaserScan 'hit_class' entries must be integers 0..5");
        }
        s.hit_class.push_back(static_cast<HitClass>(static_cast<int>(x)));
      });
      seen[8] = true;
    } else {
      throw InputError(fmt::format("LaserScan has an unknown member '{}'", key));
    }
  }
  in.finish();
  for (bool b : seen) {
    if (!b) throw InputError("LaserScan lacks a member (range_min_m, range_max_m and seven per-beam arrays are required)");
  }
  if (!s.consistent()) throw InputError(fmt::format("LaserScan per-beam arrays differ in length ({} ranges)", s.size()));
  return s;
}

// ---- vtb.Image -----------------------------------------------------------------------------------

namespace {
void append_image_header(const Image& v, std::string& out) {
  out += fmt::format(R"({{"width":{},"height":{},"encoding":{},"step":{},"fx_px":)", v.width, v.height,
                     json(v.encoding).dump(), v.step);
  json_text::append_number(out, v.fx_px);
  out += ",\"fy_px\":";
  json_text::append_number(out, v.fy_px);
  out += ",\"cx_px\":";
  json_text::append_number(out, v.cx_px);
  out += ",\"cy_px\":";
  json_text::append_number(out, v.cy_px);
}
}  // namespace

void append_image_text(const Image& v, std::string& out) {
  append_image_header(v, out);
  out += ",\"data\":\"";
  base64_append(v.data, out);
  out += "\"}";
}

Image parse_image_text(std::string_view text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(std::string("Image: bad JSON: ") + e.what());
  }
  return PayloadTraits<Image>::from_json(j);
}

// ---- Lookup by payload type ----------------------------------------------------------------------

namespace {

/// A payload type with a fast text codec.
struct FastCodec {
  const PayloadType* type;
  void (*append)(const void* payload, std::string& out);
  std::shared_ptr<const void> (*parse)(std::string_view text);
};

template <class T, void (*Append)(const T&, std::string&), T (*Parse)(std::string_view)>
FastCodec fast_codec() {
  return {&payload_type<T>(),
          [](const void* payload, std::string& out) { Append(*static_cast<const T*>(payload), out); },
          [](std::string_view text) -> std::shared_ptr<const void> { return std::make_shared<const T>(Parse(text)); }};
}

const FastCodec* find_fast_codec(const PayloadType& type) {
  static const std::array<FastCodec, 2> codecs{fast_codec<LaserScan, append_laser_scan_text, parse_laser_scan_text>(),
                                               fast_codec<Image, append_image_text, parse_image_text>()};
  for (const FastCodec& codec : codecs) {
    if (codec.type == &type) return &codec;
  }
  return nullptr;
}

/// The first number in `j` that is not finite (nlohmann would dump it as null): true, with its
/// JSON pointer in `pointer` and the value in `value`. Explicit nulls are not numbers and pass.
bool find_non_finite(const json& j, std::string& pointer, double& value) {
  if (j.is_number_float()) {
    value = j.get<double>();
    return !std::isfinite(value);
  }
  const auto prepend = [&](const std::string& key) {
    std::string step = "/";
    step += key;
    pointer.insert(0, step);
  };
  if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (find_non_finite(j[i], pointer, value)) {
        prepend(std::to_string(i));
        return true;
      }
    }
  } else if (j.is_object()) {
    for (const auto& [key, element] : j.items()) {
      if (find_non_finite(element, pointer, value)) {
        prepend(key);
        return true;
      }
    }
  }
  return false;
}

}  // namespace

void append_payload_text(const PayloadType& type, const void* payload, std::string& out) {
  if (const FastCodec* codec = find_fast_codec(type)) {
    codec->append(payload, out);
    return;
  }
  const json j = type.encode(payload);
  std::string pointer;
  double value = 0.0;
  if (find_non_finite(j, pointer, value)) {
    throw RuntimeError(fmt::format("cannot write a {} whose {} is {}: JSON has no NaN or infinity, and null would "
                                   "lose the number",
                                   type.name, pointer, value));
  }
  out += j.dump();
}

std::shared_ptr<const void> parse_payload_text(const PayloadType& type, std::string_view text) {
  if (const FastCodec* codec = find_fast_codec(type)) return codec->parse(text);
  return type.decode(json::parse(text));
}

}  // namespace vtb::record
