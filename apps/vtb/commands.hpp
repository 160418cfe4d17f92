#pragma once
// The subcommands of `vtb`. Each returns the process exit status: 0 success, 1 runtime failure,
// 2 bad usage or bad input (the caller maps InputError to 2 and other errors to 1).

#include <CLI/CLI.hpp>

namespace vtb::app {

void add_run_command(CLI::App& app);
void add_validate_command(CLI::App& app);
void add_components_command(CLI::App& app);
void add_world_command(CLI::App& app);
void add_map_command(CLI::App& app);
void add_log_command(CLI::App& app);
void add_replay_command(CLI::App& app);
void add_import_command(CLI::App& app);
void add_fit_noise_command(CLI::App& app);
void add_plot_scan_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_stereo_command(CLI::App& app);

}  // namespace vtb::app
