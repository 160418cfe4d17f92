#pragma once
// Samples: an immutable payload with a timestamp (sim time) and a frame name. The payload is
// shared, never copied, between consumers; a component that changes data publishes a new one.

#include <memory>
#include <string>
#include <string_view>
#include <utility>

#include "vtb/board/payload.hpp"
#include "vtb/core/time.hpp"

namespace vtb {

/// An interned frame name: copying and comparing is as cheap as a pointer.
class Frame {
 public:
  Frame();  // the empty frame ""
  explicit Frame(std::string_view name);

  [[nodiscard]] const std::string& name() const { return *name_; }
  [[nodiscard]] bool empty() const { return name_->empty(); }
  friend bool operator==(Frame a, Frame b) { return a.name_ == b.name_; }

 private:
  const std::string* name_;
};

template <Payload T>
struct Sample {
  TimeNs stamp = 0;  ///< sim time the data refers to (ns)
  Frame frame;       ///< coordinate frame of the data
  std::shared_ptr<const T> payload;

  [[nodiscard]] const T& value() const { return *payload; }
  [[nodiscard]] const T* operator->() const { return payload.get(); }
  [[nodiscard]] explicit operator bool() const { return payload != nullptr; }
};

template <Payload T>
[[nodiscard]] Sample<T> make_sample(TimeNs stamp, Frame frame, T value) {
  return Sample<T>{stamp, frame, std::make_shared<const T>(std::move(value))};
}

/// A sample whose payload type is known only at run time (recording, playback, viewers).
struct AnySample {
  TimeNs stamp = 0;
  Frame frame;
  std::shared_ptr<const void> payload;
  const PayloadType* type = nullptr;

  template <Payload T>
  static AnySample from(const Sample<T>& s) {
    return AnySample{s.stamp, s.frame, s.payload, &payload_type<T>()};
  }
  /// The payload as JSON (the recording and `vtb log cat` form).
  [[nodiscard]] nlohmann::json to_json() const { return type->encode(payload.get()); }
};

}  // namespace vtb
