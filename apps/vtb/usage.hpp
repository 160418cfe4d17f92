#pragma once
// `vtb help [COMMAND...]`, and clear messages for a missing or unknown command: handled before
// CLI11 parses (whose message for every one of these would be "A subcommand is required").

#include <CLI/CLI.hpp>
#include <optional>

namespace vtb::app {

/// Registers `help` (for the command list) on the top-level app.
void add_help_command(CLI::App& app);

/// Walks argv down the command tree. Returns the exit status when it handled the command line
/// (help printed: 0; a missing or unknown command or option where a command is expected: a
/// message naming it and listing the commands, 2); nullopt to let CLI11 parse.
[[nodiscard]] std::optional<int> handle_help_and_unknown_commands(CLI::App& app, int argc, const char* const* argv);

}  // namespace vtb::app
