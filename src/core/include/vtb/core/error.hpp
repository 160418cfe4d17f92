#pragma once
// Error types. Bad user input (scenario files, maps, recordings, command lines) throws InputError,
// which the `vtb` command turns into exit status 2; a failure while running throws RuntimeError
// (exit status 1). Broken internal invariants are asserts, not exceptions.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace vtb {

/// Where in a user's file something is: 1-based line and column; 0 means "unknown".
struct SourceLocation {
  std::string file;
  int line = 0;
  int column = 0;

  /// "file:line:column", "file:line", or "file" — whatever is known.
  [[nodiscard]] std::string to_string() const;
};

/// Base of all vtb exceptions.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The user gave something vtb cannot accept. `what()` is the full message:
/// "file:line:col: error: <message> (<suggestion>)".
class InputError : public Error {
 public:
  explicit InputError(std::string message, std::optional<SourceLocation> where = std::nullopt,
                      std::string suggestion = {});

  [[nodiscard]] const std::string& message() const { return message_; }
  [[nodiscard]] const std::optional<SourceLocation>& where() const { return where_; }
  [[nodiscard]] const std::string& suggestion() const { return suggestion_; }

  /// The same error, placed at `where` if it has no location yet (used when a low-level parser
  /// error is rethrown by the code that knows which file and line the value came from).
  [[nodiscard]] InputError located(const SourceLocation& where) const;

 private:
  std::string message_;
  std::optional<SourceLocation> where_;
  std::string suggestion_;
};

/// Something failed while running (a sensor failed, a file could not be written...).
class RuntimeError : public Error {
 public:
  using Error::Error;
};

}  // namespace vtb
