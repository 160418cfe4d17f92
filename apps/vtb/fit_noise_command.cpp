// `vtb fit-noise LOG.mcap`: range-noise parameters from repeated scans of a static scene.

#include <fmt/format.h>

#include <iostream>
#include <memory>

#include "commands.hpp"
#include "modules.hpp"
#include "vtb/errors/fit_noise.hpp"

namespace vtb::app {

void add_fit_noise_command(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  auto o = std::make_shared<errors::FitNoiseOptions>();
  auto as_json = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "fit-noise", "estimate laser range noise (sigma, dropout rate) from scans taken while odometry stands still");
  cmd->add_option("LOG", *path, "a vtb recording with a vtb.LaserScan and a vtb.Odometry topic")->required();
  cmd->add_option("--scan-topic", o->scan_topic, "the laser scan topic")->capture_default_str();
  cmd->add_option("--odometry-topic", o->odometry_topic, "the odometry topic")->capture_default_str();
  cmd->add_option("--min-still-s", o->min_still_s, "shortest still stretch [s]")->capture_default_str();
  cmd->add_option("--max-speed", o->max_speed_mps, "|v| at or below this is still [m/s]")->capture_default_str();
  cmd->add_option("--max-yaw-rate", o->max_yaw_rate_radps, "|w| at or below this is still [rad/s]")->capture_default_str();
  cmd->add_option("--max-pose-change", o->max_pose_change_m, "pose drift allowed within a stretch [m]")
      ->capture_default_str();
  cmd->add_option("--edge-margin-s", o->edge_margin_s, "scans this close to a stretch's ends are not used [s]")
      ->capture_default_str();
  cmd->add_flag("--json", *as_json, "print the fit as JSON");
  cmd->callback([path, o, as_json] {
    const Registry registry = full_registry();
    record::RecordingReader reader(*path, registry);
    const errors::NoiseFit fit = errors::fit_range_noise(reader, *o);
    if (*as_json) {
      nlohmann::json j = fit.to_json();
      j["log"] = *path;
      j["scan_topic"] = o->scan_topic;
      j["odometry_topic"] = o->odometry_topic;
      j["min_still_s"] = o->min_still_s;
      std::cout << j.dump(2) << "\n";
    } else {
      fmt::print("{}: {} / {}\n", *path, o->scan_topic, o->odometry_topic);
      std::cout << fit.report();
    }
  });
}

}  // namespace vtb::app
