#include "vtb/board/param.hpp"

#include <fmt/format.h>

#include <cmath>

#include "vtb/core/error.hpp"
#include "vtb/core/excerpt.hpp"
#include "vtb/core/suggest.hpp"

namespace vtb {

std::string ParamBase::range_text() const {
  if (!choices_.empty()) return "one of: " + fmt::format("{}", fmt::join(choices_, ", "));
  if (min_ && max_) return fmt::format("[{}, {}]", *min_, *max_);
  if (min_) return fmt::format(">= {}", *min_);
  if (max_) return fmt::format("<= {}", *max_);
  return {};
}

void ParamBase::check_range(double v) const {
  if (!std::isfinite(v)) throw InputError(fmt::format("parameter '{}' must be a finite number, got {}", name_, v));
  if ((min_ && v < *min_) || (max_ && v > *max_)) {
    throw InputError(fmt::format("parameter '{}' = {} is outside its valid range {}", name_, v, range_text()),
                     std::nullopt, doc_.empty() ? std::string{} : name_ + ": " + doc_);
  }
}

void ParamBase::check_choice(const std::string& v) const {
  if (choices_.empty()) return;
  for (const auto& c : choices_) {
    if (c == v) return;
  }
  throw InputError(fmt::format("parameter '{}' = {} is not allowed ({})", name_, quote_excerpt(v), range_text()), std::nullopt,
                   suggestion_for(v, choices_));
}

template <ParamValue T>
Param<T>::Param(std::string name) : ParamBase(std::move(name), std::string(param_type_name<T>())) {}

template <ParamValue T>
Param<T>::Param(std::string name, T default_value)
    : ParamBase(std::move(name), std::string(param_type_name<T>())), value_(default_value), default_(std::move(default_value)) {
  has_default_ = true;
  has_value_ = true;
}

template <ParamValue T>
void Param<T>::set(T v) {
  if constexpr (std::same_as<T, std::int64_t> || std::same_as<T, double>) {
    check_range(static_cast<double>(v));
  } else if constexpr (std::same_as<T, std::vector<double>>) {
    for (double x : v) check_range(x);
  } else if constexpr (std::same_as<T, std::string>) {
    check_choice(v);
  }
  value_ = std::move(v);
  has_value_ = true;
  if (sink_) sink_(value_);
}

namespace {
[[noreturn]] void wrong_type(const std::string& name, std::string_view expected, const nlohmann::json& got) {
  // The value is quoted as an excerpt: a long list or string must not flood the message.
  throw InputError(fmt::format("parameter '{}' expects {}, got {} {}", name, expected, got.type_name(),
                               quote_excerpt(got.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace))));
}
}  // namespace

template <ParamValue T>
void Param<T>::set_json(const nlohmann::json& j) {
  if constexpr (std::same_as<T, bool>) {
    if (!j.is_boolean()) wrong_type(name_, "true or false", j);
    set(j.get<bool>());
  } else if constexpr (std::same_as<T, std::int64_t>) {
    if (j.is_number_integer()) {
      set(j.get<std::int64_t>());
    } else if (j.is_number_float() && std::floor(j.get<double>()) == j.get<double>() &&
               std::abs(j.get<double>()) < 9.0e15) {
      set(static_cast<std::int64_t>(j.get<double>()));
    } else {
      wrong_type(name_, "an integer", j);
    }
  } else if constexpr (std::same_as<T, double>) {
    if (!j.is_number()) wrong_type(name_, "a number", j);
    set(j.get<double>());
  } else if constexpr (std::same_as<T, std::string>) {
    if (!j.is_string()) wrong_type(name_, "a string", j);
    set(j.get<std::string>());
  } else {
    if (!j.is_array()) wrong_type(name_, "a list of numbers", j);
    std::vector<double> v;
    v.reserve(j.size());
    for (const auto& e : j) {
      if (!e.is_number()) wrong_type(name_, "a list of numbers", j);
      v.push_back(e.get<double>());
    }
    set(std::move(v));
  }
  given_ = true;
}

template class Param<bool>;
template class Param<std::int64_t>;
template class Param<double>;
template class Param<std::string>;
template class Param<std::vector<double>>;

}  // namespace vtb
