#include "vtb/board/port.hpp"

#include <fmt/format.h>

#include <mutex>
#include <set>

#include "vtb/board/component.hpp"
#include "vtb/core/error.hpp"

namespace vtb {

std::string_view to_string(OutputRole role) {
  switch (role) {
    case OutputRole::kData: return "data";
    case OutputRole::kGroundTruth: return "ground_truth";
  }
  return "data";
}

OutputRole parse_output_role(std::string_view name) {
  return name == "ground_truth" ? OutputRole::kGroundTruth : OutputRole::kData;
}

namespace {
// Interned frame names live for the whole process; the set only grows (frame names are few).
const std::string* intern(std::string_view name) {
  static std::mutex mutex;
  static std::set<std::string, std::less<>> names;
  std::lock_guard lock(mutex);
  auto it = names.find(name);
  if (it == names.end()) it = names.emplace(name).first;
  return &*it;
}
}  // namespace

Frame::Frame() : name_(intern("")) {}
Frame::Frame(std::string_view name) : name_(intern(name)) {}

std::string OutputBase::topic() const { return topic_.empty() ? owner_->name() + "." + name_ : topic_; }

void OutputBase::set_post_on_change(bool on) {
  if (on && !type_->equal) {
    throw InputError(fmt::format("output '{}.{}' of type {} cannot post on change: the type has no equality",
                                 owner_->name(), name_, type_->name));
  }
  post_on_change_ = on;
}

void OutputBase::connect(InputBase& input) {
  subscribers_.push_back(&input);
  input.attach(*this);
  ensure_capacity(input.depth());
}

void OutputBase::ensure_capacity(std::size_t n) {
  if (n > capacity_) {
    capacity_ = n;
    resize_ring(n);
  }
}

void OutputBase::announce(const AnySample& sample) {
  ++published_;
  for (const auto& tap : taps_) tap(*this, sample);
  for (InputBase* input : subscribers_) input->notify();
}

bool OutputBase::blocked() const { return !owner_->enabled(); }

void throw_type_mismatch(const OutputBase& output, const AnySample& sample) {
  throw InputError(fmt::format("cannot publish a {} sample on {}.{}, which carries {}",
                               sample.type != nullptr ? sample.type->name : "untyped", output.owner().name(),
                               output.name(), output.type().name));
}

void InputBase::attach(OutputBase& source) {
  source_ = &source;
  cursor_ = source.published();
}

void InputBase::notify() {
  if (kind_ == InputKind::kTrigger) owner_->mark_triggered();
}

void InputBase::skip_lost() {
  const std::uint64_t head = source_->published();
  const std::uint64_t capacity = source_->capacity();
  if (head > capacity && cursor_ < head - capacity) {
    dropped_ += head - capacity - cursor_;
    cursor_ = head - capacity;
  }
}

}  // namespace vtb
