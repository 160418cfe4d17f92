#include "vtb/core/error.hpp"

#include <fmt/format.h>

namespace vtb {

std::string SourceLocation::to_string() const {
  if (line <= 0) return file;
  if (column <= 0) return fmt::format("{}:{}", file, line);
  return fmt::format("{}:{}:{}", file, line, column);
}

namespace {
std::string compose(const std::string& message, const std::optional<SourceLocation>& where,
                    const std::string& suggestion) {
  std::string text;
  if (where && !where->file.empty()) text = where->to_string() + ": ";
  text += "error: " + message;
  if (!suggestion.empty()) text += " (" + suggestion + ")";
  return text;
}
}  // namespace

InputError::InputError(std::string message, std::optional<SourceLocation> where, std::string suggestion)
    : Error(compose(message, where, suggestion)),
      message_(std::move(message)),
      where_(std::move(where)),
      suggestion_(std::move(suggestion)) {}

InputError InputError::located(const SourceLocation& where) const {
  if (where_ && !where_->file.empty()) return *this;
  return InputError(message_, where, suggestion_);
}

}  // namespace vtb
