#pragma once
// Payload types. Every payload type is described once: a stable name ("vtb.Scalar"), a JSON
// encoder/decoder and a JSON Schema. The description is what makes a port recordable,
// replayable and viewable without the recorder knowing the C++ type.
//
// To make a struct a payload, specialize PayloadTraits:
//
//   template <> struct PayloadTraits<MyScan> {
//     static constexpr std::string_view name = "vtb.MyScan";
//     static nlohmann::json to_json(const MyScan&);
//     static MyScan from_json(const nlohmann::json&);   // throws InputError on bad input
//     static nlohmann::json schema();                    // JSON Schema (draft 2020-12)
//   };

#include <concepts>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <typeindex>

namespace vtb {

template <class T>
struct PayloadTraits;  // specialized per payload type

template <class T>
concept Payload = requires(const T& value, const nlohmann::json& j) {
  { PayloadTraits<T>::name } -> std::convertible_to<std::string_view>;
  { PayloadTraits<T>::to_json(value) } -> std::same_as<nlohmann::json>;
  { PayloadTraits<T>::from_json(j) } -> std::same_as<T>;
  { PayloadTraits<T>::schema() } -> std::same_as<nlohmann::json>;
};

/// The type-erased description of one payload type. One instance per type for the whole process
/// (see payload_type<T>()), so ports compare types by address.
struct PayloadType {
  std::string name;
  std::type_index cpp_type;
  nlohmann::json schema;
  std::function<nlohmann::json(const void*)> encode;
  std::function<std::shared_ptr<const void>(const nlohmann::json&)> decode;
  /// Equality of two payloads of this type; empty when the type has no operator==.
  std::function<bool(const void*, const void*)> equal;
};

template <Payload T>
const PayloadType& payload_type() {
  static const PayloadType description = [] {
    PayloadType d{std::string(PayloadTraits<T>::name), std::type_index(typeid(T)), PayloadTraits<T>::schema(),
                  [](const void* p) { return PayloadTraits<T>::to_json(*static_cast<const T*>(p)); },
                  [](const nlohmann::json& j) -> std::shared_ptr<const void> {
                    return std::make_shared<const T>(PayloadTraits<T>::from_json(j));
                  },
                  {}};
    if constexpr (std::equality_comparable<T>) {
      d.equal = [](const void* a, const void* b) { return *static_cast<const T*>(a) == *static_cast<const T*>(b); };
    }
    return d;
  }();
  return description;
}

}  // namespace vtb
