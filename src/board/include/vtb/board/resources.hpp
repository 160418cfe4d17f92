#pragma once
// Shared, read-only resources of a run (the world, the truth catalogue, ...), looked up by type.
// They are built before the components and outlive them; components hold plain references.

#include <any>
#include <memory>
#include <string>
#include <typeindex>
#include <unordered_map>

namespace vtb {

/// Files that came with the run's input, by name: the attachments of a recording being replayed
/// (`vtb replay`; record::RecordingAttachments reads them), which the scenario's sections may use
/// (`map: {attachment: map.csv}`). Put into Resources as `Attachments`.
class Attachments {
 public:
  virtual ~Attachments() = default;
  /// Where they come from, for messages (the recording's path).
  [[nodiscard]] virtual std::string source() const = 0;
  /// The bytes of attachment `name`; throws InputError naming the attachments there are.
  [[nodiscard]] virtual std::string read(const std::string& name) const = 0;
};

class Resources {
 public:
  template <class T>
  void put(std::shared_ptr<T> resource) {
    items_[std::type_index(typeid(T))] = std::shared_ptr<const void>(std::move(resource));
  }
  /// The resource of type T, or nullptr.
  template <class T>
  [[nodiscard]] const T* find() const {
    auto it = items_.find(std::type_index(typeid(T)));
    return it == items_.end() ? nullptr : static_cast<const T*>(it->second.get());
  }

 private:
  std::unordered_map<std::type_index, std::shared_ptr<const void>> items_;
};

}  // namespace vtb
