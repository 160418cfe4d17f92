#pragma once
// Quoting user input in messages. A message that echoes what the user gave (a token of a file, a
// YAML value, a command-line argument) quotes a bounded, escaped excerpt: a 5 MB token or raw
// control bytes must not flood or garble a terminal.

#include <cstddef>
#include <string>
#include <string_view>

namespace vtb {

/// `text` in single quotes, at most `max_bytes` bytes of it (cut at a character boundary, with
/// "…" and the full size appended), with control bytes, quotes, backslashes and bytes that are not
/// UTF-8 written as escapes (\n, \t, \', \\, \xNN).
[[nodiscard]] std::string quote_excerpt(std::string_view text, std::size_t max_bytes = 60);

/// The same without the quotes, for text that is placed inside other quoting.
[[nodiscard]] std::string escape_excerpt(std::string_view text, std::size_t max_bytes = 60);

/// True if `text` is valid UTF-8 (no overlong forms, no surrogates, nothing above U+10FFFF).
[[nodiscard]] bool is_valid_utf8(std::string_view text);

}  // namespace vtb
