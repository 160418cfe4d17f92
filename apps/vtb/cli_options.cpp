#include "cli_options.hpp"

#include <charconv>
#include <limits>

namespace vtb::app {

CLI::Option* add_seed_option(CLI::App& cmd, std::optional<std::uint64_t>& seed, const std::string& doc,
                             const std::string& name) {
  const CLI::Validator whole_number(
      [](std::string& text) -> std::string {
        std::uint64_t value = 0;
        const char* end = text.data() + text.size();
        const auto [at, error] = std::from_chars(text.data(), end, value);
        if (error == std::errc::result_out_of_range) {
          return "the seed " + text + " does not fit in 64 bits (the largest is " +
                 std::to_string(std::numeric_limits<std::uint64_t>::max()) + ")";
        }
        if (error != std::errc() || at != end) {
          return "the seed must be a whole number from 0 to " + std::to_string(std::numeric_limits<std::uint64_t>::max()) +
                 ", not '" + text + "'";
        }
        return {};
      },
      "0..2^64-1", "seed");
  return cmd.add_option(name, seed, doc)->check(whole_number);
}

}  // namespace vtb::app
