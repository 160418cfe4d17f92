#include "usage.hpp"

#include <fmt/format.h>

#include <iostream>
#include <string>
#include <vector>

#include "vtb/core/suggest.hpp"

namespace vtb::app {

namespace {

std::vector<CLI::App*> commands_of(CLI::App& app) {
  return app.get_subcommands([](CLI::App*) { return true; });
}

CLI::App* find_command(CLI::App& app, const std::string& name) {
  for (CLI::App* c : commands_of(app)) {
    if (c->get_name() == name) return c;
  }
  return nullptr;
}

/// "<path>: <problem>" and the command list, on stderr; returns 2.
int command_error(CLI::App& app, const std::string& path, const std::string& problem, const std::string& word) {
  std::vector<std::string> names;
  std::string list;
  for (CLI::App* c : commands_of(app)) {
    names.push_back(c->get_name());
    list += fmt::format("  {:<12} {}\n", c->get_name(), c->get_description());
  }
  std::string suggestion = word.empty() ? std::string() : suggestion_for(word, names);
  if (!suggestion.starts_with("did you mean")) suggestion.clear();  // the list follows anyway
  fmt::print(stderr, "{}: {}{}\ncommands:\n{}Run `{} COMMAND --help` (or `vtb help COMMAND`) for a command's options.\n",
             path, problem, suggestion.empty() ? "" : " (" + suggestion + ")", list, path);
  return 2;
}

bool is_help_flag(const std::string& arg) { return arg == "-h" || arg == "--help"; }

}  // namespace

void add_help_command(CLI::App& app) {
  // Never parsed by CLI11: handle_help_and_unknown_commands() prints the help first.
  app.add_subcommand("help", "show the help of vtb or of a command: vtb help [COMMAND [SUBCOMMAND]]")->allow_extras();
}

std::optional<int> handle_help_and_unknown_commands(CLI::App& app, int argc, const char* const* argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && args.front() == "help") {
    CLI::App* at = &app;
    std::string path = "vtb";
    for (std::size_t i = 1; i < args.size(); ++i) {
      CLI::App* next = find_command(*at, args[i]);
      if (next == nullptr) return command_error(*at, path, fmt::format("no command '{}'", args[i]), args[i]);
      at = next;
      path += " " + args[i];
    }
    std::cout << at->help();
    return 0;
  }
  CLI::App* at = &app;
  std::string path = "vtb";
  for (const std::string& arg : args) {
    if (at->get_require_subcommand_min() == 0) return std::nullopt;  // this command's own arguments follow
    if (is_help_flag(arg) || (at == &app && arg == "--version")) return std::nullopt;
    if (arg.starts_with("-")) return command_error(*at, path, fmt::format("unknown option '{}'; a command comes first", arg), {});
    CLI::App* next = find_command(*at, arg);
    if (next == nullptr) return command_error(*at, path, fmt::format("unknown command '{}'", arg), arg);
    at = next;
    path += " " + arg;
  }
  if (at->get_require_subcommand_min() > 0) return command_error(*at, path, "which command?", {});
  return std::nullopt;
}

}  // namespace vtb::app
