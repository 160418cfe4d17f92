// vtb: the virtual testbed's command line.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "commands.hpp"
#include "usage.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"vtb: virtual testbed for the self-localization of planetary exploration robots", "vtb"};
  app.set_version_flag("--version", fmt::format("vtb {} (git {})", vtb::version(), vtb::git_revision()),
                       "print the version and exit");
  app.require_subcommand(1);
  app.footer("Run `vtb COMMAND --help` (or `vtb help COMMAND`) for a command's options. Exit status: 0 success, "
             "1 runtime failure, 2 bad usage or input (including an output path that cannot be written).");
  vtb::app::add_run_command(app);
  vtb::app::add_validate_command(app);
  vtb::app::add_components_command(app);
  vtb::app::add_world_command(app);
  vtb::app::add_map_command(app);
  vtb::app::add_import_command(app);
  vtb::app::add_fit_noise_command(app);
  vtb::app::add_plot_scan_command(app);
  vtb::app::add_stereo_command(app);
  vtb::app::add_log_command(app);
  vtb::app::add_replay_command(app);
  vtb::app::add_sweep_command(app);
  vtb::app::add_help_command(app);
  if (const auto status = vtb::app::handle_help_and_unknown_commands(app, argc, argv)) return *status;

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const vtb::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
