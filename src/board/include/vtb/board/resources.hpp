#pragma once
// Shared, read-only resources of a run (the world, the truth catalogue, ...), looked up by type.
// They are built before the components and outlive them; components hold plain references.

#include <any>
#include <memory>
#include <typeindex>
#include <unordered_map>

namespace vtb {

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
