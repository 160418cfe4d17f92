#pragma once
// Command-line options that several commands share, with their checks.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>

namespace vtb::app {

/// `--seed N` (or another name): a whole number 0 .. 2^64 - 1. Anything else (a sign, a fraction,
/// a number that does not fit) is bad usage, not wrapped.
CLI::Option* add_seed_option(CLI::App& cmd, std::optional<std::uint64_t>& seed, const std::string& doc,
                             const std::string& name = "--seed");

}  // namespace vtb::app
