#pragma once
// Component parameters. A component declares its parameters in its constructor with a type, a
// default (or none: then the scenario must set it), a unit, a valid range and a one-line doc.
// The registry turns these declarations into `vtb components` output and docs/components.md.
//
//   Param<double>& max_range_ = param<double>("max_range_m", 30.0)
//                                   .unit("m").range(0.1, 1000.0).doc("farthest return");
//
// A parameter of an algorithm is bound to the field of its Options struct instead
// (Component::bind): the default is the field's, every value the parameter takes is written to the
// field, and the Options' validate() stays the one place that checks combinations.

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace vtb {

/// The value types a parameter can have.
template <class T>
concept ParamValue = std::same_as<T, bool> || std::same_as<T, std::int64_t> || std::same_as<T, double> ||
                     std::same_as<T, std::string> || std::same_as<T, std::vector<double>>;

class ParamBase {
 public:
  ParamBase(std::string name, std::string type_name) : name_(std::move(name)), type_name_(std::move(type_name)) {}
  virtual ~ParamBase() = default;
  ParamBase(const ParamBase&) = delete;
  ParamBase& operator=(const ParamBase&) = delete;

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] const std::string& type_name() const { return type_name_; }
  [[nodiscard]] const std::string& unit_text() const { return unit_; }
  [[nodiscard]] const std::string& doc_text() const { return doc_; }
  [[nodiscard]] bool runtime_changeable() const { return runtime_; }
  [[nodiscard]] bool required() const { return !has_default_; }
  /// True once the scenario (or a default) gave the parameter a value.
  [[nodiscard]] bool has_value() const { return has_value_; }
  /// True when the scenario (or --set, or a scheduled change) gave the value, not the default.
  [[nodiscard]] bool given() const { return given_; }
  [[nodiscard]] std::optional<double> min_value() const { return min_; }
  [[nodiscard]] std::optional<double> max_value() const { return max_; }
  [[nodiscard]] const std::vector<std::string>& choices() const { return choices_; }

  /// Sets the value from JSON (scenario values and --set overrides are converted to JSON first).
  /// Throws InputError (without location) naming the parameter when the value has the wrong type
  /// or lies outside the valid range.
  virtual void set_json(const nlohmann::json& value) = 0;
  [[nodiscard]] virtual nlohmann::json value_json() const = 0;
  [[nodiscard]] virtual nlohmann::json default_json() const = 0;
  /// "[0.1, 1000]", "one of: a, b", or "".
  [[nodiscard]] std::string range_text() const;

 protected:
  void check_range(double v) const;
  void check_choice(const std::string& v) const;

  std::string name_;
  std::string type_name_;
  std::string unit_;
  std::string doc_;
  bool runtime_ = false;
  bool has_default_ = false;
  bool has_value_ = false;
  bool given_ = false;
  std::optional<double> min_;
  std::optional<double> max_;
  std::vector<std::string> choices_;
};

template <ParamValue T>
class Param final : public ParamBase {
 public:
  explicit Param(std::string name);
  Param(std::string name, T default_value);

  Param& unit(std::string u) {
    unit_ = std::move(u);
    return *this;
  }
  Param& doc(std::string d) {
    doc_ = std::move(d);
    return *this;
  }
  /// Valid range, inclusive (numbers; for vectors it applies to every element).
  Param& range(double lo, double hi) {
    min_ = lo;
    max_ = hi;
    return *this;
  }
  Param& at_least(double lo) {
    min_ = lo;
    return *this;
  }
  /// Allowed values of a string parameter.
  Param& one_of(std::vector<std::string> allowed) {
    choices_ = std::move(allowed);
    return *this;
  }
  /// The parameter can be changed while the scenario runs (an event is recorded on change).
  Param& runtime() {
    runtime_ = true;
    return *this;
  }
  /// Every value the parameter takes from now on (scenario, --set, a runtime change) is also
  /// handed to `sink`, and so is the current one (Component::bind writes option fields this way).
  Param& write_to(std::function<void(const T&)> sink) {
    sink_ = std::move(sink);
    if (has_value_) sink_(value_);
    return *this;
  }

  [[nodiscard]] const T& value() const { return value_; }
  [[nodiscard]] const T& operator*() const { return value_; }
  /// Sets the value with range checks (used by tests and by components' own defaults).
  void set(T v);

  void set_json(const nlohmann::json& j) override;
  [[nodiscard]] nlohmann::json value_json() const override { return value_; }
  [[nodiscard]] nlohmann::json default_json() const override {
    return has_default_ ? nlohmann::json(default_) : nlohmann::json();
  }

 private:
  T value_{};
  T default_{};
  std::function<void(const T&)> sink_;
};

/// The name of a parameter value type as shown to users ("double", "int", ...).
template <ParamValue T>
constexpr std::string_view param_type_name() {
  if constexpr (std::same_as<T, bool>) return "bool";
  if constexpr (std::same_as<T, std::int64_t>) return "int";
  if constexpr (std::same_as<T, double>) return "double";
  if constexpr (std::same_as<T, std::string>) return "string";
  if constexpr (std::same_as<T, std::vector<double>>) return "double[]";
}

extern template class Param<bool>;
extern template class Param<std::int64_t>;
extern template class Param<double>;
extern template class Param<std::string>;
extern template class Param<std::vector<double>>;

}  // namespace vtb
