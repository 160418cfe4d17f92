#pragma once
// The JSON text of payloads in a recording (the "data" of every vtb message).
//
// A payload's JSON is its PayloadTraits::to_json. For the bulky types the recording has faster
// codecs that write and read the same JSON document directly as text: vtb.LaserScan (the bulk of
// a laser recording; numbers in their shortest float form, float_text.hpp) and vtb.Image (the
// pixels as one base64 string). Every other type goes through nlohmann::json
// (PayloadType::encode / decode). The recording writer and reader look the codec up by payload
// type, so board and the payload types know nothing of these paths.

#include <memory>
#include <string>
#include <string_view>

#include "vtb/board/payload.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::record {

/// Appends the JSON text of `payload` (of `type`): the type's fast codec if it has one, else
/// type.encode(payload).dump(). A number that is not finite (NaN, infinity) throws RuntimeError
/// naming the type and the member instead of becoming a silent null; a type that means "none" by
/// null writes an explicit null (vtb.LaserScan's per-beam arrays: +inf range = no return).
void append_payload_text(const PayloadType& type, const void* payload, std::string& out);
/// Parses the JSON text of a payload of `type` (the fast codec if the type has one, else
/// type.decode(nlohmann::json::parse(text))). Throws on anything it cannot read.
[[nodiscard]] std::shared_ptr<const void> parse_payload_text(const PayloadType& type, std::string_view text);

/// The fast codec of vtb.LaserScan: the JSON of PayloadTraits<LaserScan>::to_json, with floats
/// in std::to_chars' shortest form and non-finite ones as null. Parsing accepts the members in any
/// order (and the output of to_json().dump()); throws InputError on a missing, unknown or
/// malformed member.
void append_laser_scan_text(const LaserScan& scan, std::string& out);
[[nodiscard]] LaserScan parse_laser_scan_text(std::string_view text);

/// The fast codec of vtb.Image: the JSON of PayloadTraits<Image>::to_json written without
/// building a nlohmann::json of the (base64) pixels. Parsing throws InputError.
void append_image_text(const Image& image, std::string& out);
[[nodiscard]] Image parse_image_text(std::string_view text);

}  // namespace vtb::record
