#pragma once
// Ports. An Output<T> keeps the last N samples it published in a ring; every connected Input<T>
// reads from that ring through its own cursor (push-notify, lazy pull: publishing stores one
// shared pointer and notifies; nothing is copied or converted until a consumer reads). A sample
// that leaves the ring before a consumer read it is counted as a drop on that consumer's input.
//
// A trigger input schedules its component to run in the same instant when fresh data arrives;
// a passive input is only read when its component runs for another reason.
//
// Ownership: a Component owns its ports; an Output knows its connected Inputs by plain pointer
// and an Input its source Output; the Board owns all components, so all of them live equally long.

#include <cassert>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "vtb/board/sample.hpp"

namespace vtb {

class Component;
class InputBase;

enum class InputKind {
  kTrigger,  ///< fresh data runs the component (after its producer, within the same instant)
  kPassive,  ///< read when the component runs; never schedules it
};

/// What an output's samples are for, beyond their type. Consumers that need "the ground truth"
/// (metrics, the report, the recording's frame tree) find it by role, never by a port's name.
enum class OutputRole : std::uint8_t {
  kData = 0,         ///< ordinary data
  kGroundTruth = 1,  ///< the true pose of the robot (a simulation's, or a data set's reference)
};
/// "data" | "ground_truth"
[[nodiscard]] std::string_view to_string(OutputRole role);
/// The role named by to_string(); kData for anything else.
[[nodiscard]] OutputRole parse_output_role(std::string_view name);

class OutputBase {
 public:
  OutputBase(Component& owner, std::string name, const PayloadType& type, std::string doc, Frame frame)
      : owner_(&owner), name_(std::move(name)), type_(&type), doc_(std::move(doc)), frame_(frame) {}
  virtual ~OutputBase() = default;
  OutputBase(const OutputBase&) = delete;
  OutputBase& operator=(const OutputBase&) = delete;

  [[nodiscard]] Component& owner() const { return *owner_; }
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] const PayloadType& type() const { return *type_; }
  [[nodiscard]] const std::string& doc() const { return doc_; }
  /// The frame of samples published without an explicit frame.
  [[nodiscard]] Frame default_frame() const { return frame_; }
  void set_default_frame(Frame f) { frame_ = f; }
  [[nodiscard]] OutputRole role() const { return role_; }
  void set_role(OutputRole role) { role_ = role; }
  /// The output's name in recordings and in `record.topics`: "component.port", unless set. Playback
  /// publishes each recorded topic under its recorded name, so that on a replay board the outputs
  /// of the replaced producers keep the names they had in the recorded run.
  [[nodiscard]] std::string topic() const;
  void set_topic(std::string topic) { topic_ = std::move(topic); }

  /// Samples published so far (= the sequence number of the next sample).
  [[nodiscard]] std::uint64_t published() const { return published_; }
  /// Samples not published because they equalled the previous one (post-on-change outputs).
  [[nodiscard]] std::uint64_t suppressed() const { return suppressed_; }
  [[nodiscard]] std::size_t capacity() const { return capacity_; }
  [[nodiscard]] const std::vector<InputBase*>& subscribers() const { return subscribers_; }

  /// Post only when the payload differs from the previously published one (needs operator==).
  void set_post_on_change(bool on);
  [[nodiscard]] bool post_on_change() const { return post_on_change_; }

  /// Observers of every published sample, type-erased (recorder, live view). Called synchronously.
  using Tap = std::function<void(const OutputBase&, const AnySample&)>;
  void add_tap(Tap tap) { taps_.push_back(std::move(tap)); }

  /// Publishes a type-erased sample (playback). Throws InputError on a type mismatch.
  virtual void publish_any(const AnySample& sample) = 0;
  /// The latest published sample, type-erased; nullopt before the first.
  [[nodiscard]] virtual std::optional<AnySample> latest_any() const = 0;

  // Board wiring (not for components).
  void connect(InputBase& input);
  void ensure_capacity(std::size_t n);

 protected:
  /// After the derived class stored a sample in its ring: counts it, feeds taps, notifies inputs.
  void announce(const AnySample& sample);
  [[nodiscard]] bool blocked() const;  // owner disabled

  Component* owner_;
  std::string name_;
  const PayloadType* type_;
  std::string doc_;
  Frame frame_;
  OutputRole role_ = OutputRole::kData;
  std::string topic_;  // "" = owner.port
  std::uint64_t published_ = 0;
  std::uint64_t suppressed_ = 0;
  std::size_t capacity_ = 1;
  bool post_on_change_ = false;
  std::vector<InputBase*> subscribers_;
  std::vector<Tap> taps_;
  virtual void resize_ring(std::size_t n) = 0;
};

/// Throws the InputError for publishing a sample of the wrong type on `output`.
[[noreturn]] void throw_type_mismatch(const OutputBase& output, const AnySample& sample);

template <Payload T>
class Output final : public OutputBase {
 public:
  Output(Component& owner, std::string name, std::string doc, Frame frame)
      : OutputBase(owner, std::move(name), payload_type<T>(), std::move(doc), frame), ring_(1) {}

  /// Publishes a sample. A disabled owner publishes nothing.
  void publish(Sample<T> sample) {
    if (blocked()) return;
    forward(std::move(sample));
  }
  /// Publishes a new payload stamped `stamp` in the output's default frame.
  void publish(TimeNs stamp, T value) { publish(make_sample(stamp, frame_, std::move(value))); }
  /// Publishes even when the owner is disabled (the bypass of a switched-off filter).
  void forward(Sample<T> sample) {
    assert(sample.payload != nullptr);
    if (post_on_change_ && published_ > 0 && *ring_[(published_ - 1) % ring_.size()].payload == *sample.payload) {
      ++suppressed_;
      return;
    }
    ring_[published_ % ring_.size()] = sample;
    if (taps_.empty()) {
      announce_fast();
    } else {
      announce(AnySample::from(sample));
    }
  }

  /// The sample with sequence number `seq`; it must still be in the ring.
  [[nodiscard]] const Sample<T>& at(std::uint64_t seq) const {
    assert(seq < published_ && seq + ring_.size() >= published_);
    return ring_[seq % ring_.size()];
  }
  [[nodiscard]] std::optional<Sample<T>> latest() const {
    if (published_ == 0) return std::nullopt;
    return at(published_ - 1);
  }

  void publish_any(const AnySample& sample) override;
  [[nodiscard]] std::optional<AnySample> latest_any() const override {
    if (published_ == 0) return std::nullopt;
    return AnySample::from(at(published_ - 1));
  }

 private:
  void announce_fast();
  void resize_ring(std::size_t n) override;
  std::vector<Sample<T>> ring_;
};

class InputBase {
 public:
  InputBase(Component& owner, std::string name, const PayloadType& type, InputKind kind, std::string doc,
            std::size_t depth)
      : owner_(&owner), name_(std::move(name)), type_(&type), kind_(kind), doc_(std::move(doc)), depth_(depth) {}
  virtual ~InputBase() = default;
  InputBase(const InputBase&) = delete;
  InputBase& operator=(const InputBase&) = delete;

  [[nodiscard]] Component& owner() const { return *owner_; }
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] const PayloadType& type() const { return *type_; }
  [[nodiscard]] InputKind kind() const { return kind_; }
  [[nodiscard]] const std::string& doc() const { return doc_; }
  /// How many unread samples this input keeps before it counts drops.
  [[nodiscard]] std::size_t depth() const { return depth_; }
  /// The role of the output this input is meant for: kGroundTruth marks an input that takes the
  /// true pose (a simulated sensor's, a scorer's), which the `robot` section connects to the rover.
  [[nodiscard]] OutputRole source_role() const { return source_role_; }
  void set_source_role(OutputRole role) { source_role_ = role; }
  [[nodiscard]] bool connected() const { return source_ != nullptr; }
  [[nodiscard]] const OutputBase* source() const { return source_; }
  /// Samples that left the producer's ring before this input read them.
  [[nodiscard]] std::uint64_t dropped() const { return dropped_; }
  /// Samples read through this input.
  [[nodiscard]] std::uint64_t received() const { return received_; }
  /// Unread samples are waiting.
  [[nodiscard]] bool has_new() const { return source_ != nullptr && cursor_ < source_->published(); }

  // Board wiring (not for components).
  void attach(OutputBase& source);
  /// Called by the source after each publish.
  void notify();

 protected:
  /// Moves the cursor past samples that the ring no longer holds, counting them as drops.
  void skip_lost();

  Component* owner_;
  std::string name_;
  const PayloadType* type_;
  InputKind kind_;
  std::string doc_;
  std::size_t depth_;
  OutputRole source_role_ = OutputRole::kData;
  OutputBase* source_ = nullptr;
  std::uint64_t cursor_ = 0;  // sequence number of the next unread sample
  std::uint64_t dropped_ = 0;
  std::uint64_t received_ = 0;
};

template <Payload T>
class Input final : public InputBase {
 public:
  Input(Component& owner, std::string name, InputKind kind, std::string doc, std::size_t depth)
      : InputBase(owner, std::move(name), payload_type<T>(), kind, std::move(doc), depth) {}

  /// Calls f(const Sample<T>&) for every unread sample, oldest first, and marks them read.
  template <class F>
  void consume(F&& f) {
    if (source_ == nullptr) return;
    skip_lost();
    const auto& out = static_cast<const Output<T>&>(*source_);
    const std::uint64_t end = out.published();
    for (; cursor_ < end; ++cursor_) {
      ++received_;
      f(out.at(cursor_));
    }
  }

  /// All unread samples, oldest first (marks them read).
  [[nodiscard]] std::vector<Sample<T>> take() {
    std::vector<Sample<T>> samples;
    consume([&](const Sample<T>& s) { samples.push_back(s); });
    return samples;
  }

  /// The newest sample (read or not), marking everything read; nullopt before the first sample.
  /// Samples skipped over are counted as drops only if they had left the ring.
  [[nodiscard]] std::optional<Sample<T>> latest() {
    if (source_ == nullptr || source_->published() == 0) return std::nullopt;
    skip_lost();
    const auto& out = static_cast<const Output<T>&>(*source_);
    received_ += out.published() - cursor_;
    cursor_ = out.published();
    return out.at(cursor_ - 1);
  }

  /// The newest sample without marking anything read.
  [[nodiscard]] std::optional<Sample<T>> peek_latest() const {
    if (source_ == nullptr) return std::nullopt;
    return static_cast<const Output<T>&>(*source_).latest();
  }
};

// ---- template definitions ----

template <Payload T>
void Output<T>::announce_fast() {
  ++published_;
  for (InputBase* input : subscribers_) input->notify();
}

template <Payload T>
void Output<T>::publish_any(const AnySample& sample) {
  if (sample.type != type_) {
    throw_type_mismatch(*this, sample);
  }
  publish(Sample<T>{sample.stamp, sample.frame, std::static_pointer_cast<const T>(sample.payload)});
}

template <Payload T>
void Output<T>::resize_ring(std::size_t n) {
  // Only called while wiring, before anything was published.
  assert(published_ == 0);
  ring_.assign(n, Sample<T>{});
}

}  // namespace vtb
