// `vtb import FORMAT PATH -o FILE.mcap`: real data sets into vtb recordings.

#include <fmt/format.h>

#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "vtb/record/importers.hpp"

namespace vtb::app {

namespace {

struct CommonFlags {
  std::string output;
  double time_tolerance_s = 1.0;
  std::uint64_t max_lines = 0;
  bool quiet = false;
  bool json = false;
};

void add_common(CLI::App& cmd, CommonFlags& flags, bool with_max_lines) {
  cmd.add_option("-o,--output", flags.output, "the recording to write (.mcap; replaced when the import succeeds, never an input; folders created)")->required();
  cmd.add_option("--time-tolerance", flags.time_tolerance_s,
                 "seconds a sample may be stamped before its topic's previous sample (kept, counted); more is an error")
      ->capture_default_str();
  if (with_max_lines) cmd.add_option("--max-lines", flags.max_lines, "stop after this many data lines (0 = all)");
  cmd.add_flag("--quiet,-q", flags.quiet, "no progress lines");
  cmd.add_flag("--json", flags.json, "print the import summary as JSON");
}

record::ImportOptions common_options(const CommonFlags& flags) {
  // The output is checked (and refused if it is one of the inputs) by the importer, after it has
  // noted its inputs and before it writes anything.
  record::ImportOptions o;
  o.output = flags.output;
  o.time_tolerance_s = flags.time_tolerance_s;
  o.max_lines = flags.max_lines;
  if (!flags.quiet) {
    o.progress = [](std::uint64_t lines, double fraction) {
      std::fprintf(stderr, "import: %llu lines, %.0f %%\n", static_cast<unsigned long long>(lines), 100.0 * fraction);
    };
  }
  return o;
}

void print_summary(const record::ImportSummary& summary, const CommonFlags& flags) {
  for (const auto& w : summary.warnings) std::fprintf(stderr, "import: warning: %s\n", w.c_str());
  if (flags.json) {
    std::cout << summary.to_json().dump(2) << "\n";
  } else {
    std::cout << summary.report();
  }
}

}  // namespace

void add_import_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("import", "import a real data set into a vtb recording (MCAP)");
  cmd->require_subcommand(1);

  {
    auto o = std::make_shared<record::MrclamOptions>();
    auto flags = std::make_shared<CommonFlags>();
    CLI::App* sub = cmd->add_subcommand("mrclam", "UTIAS MRCLAM: odometry, barcode sightings, Vicon truth, landmark map");
    sub->add_option("PATH", o->dataset_dir, "the MRCLAM_DatasetN folder")->required();
    sub->add_option("--robot", o->robot, "robot number 1..5")->capture_default_str();
    sub->add_option("--range-sigma", o->range_sigma_m, "sighting range sigma [m]")->capture_default_str();
    sub->add_option("--bearing-sigma", o->bearing_sigma_rad, "sighting bearing sigma [rad]")->capture_default_str();
    sub->add_option("--tube-diameter", o->tube_diameter_m, "landmark tube diameter in map.csv [m] (an assumption)")
        ->capture_default_str();
    sub->add_flag("--odometry-from-truth", o->odometry_from_truth,
                  "start dead reckoning at the ground-truth pose instead of (0, 0, 0)");
    add_common(*sub, *flags, false);
    sub->callback([o, flags] {
      o->common = common_options(*flags);
      print_summary(record::import_mrclam(*o), *flags);
    });
  }
  {
    auto o = std::make_shared<record::CarmenOptions>();
    auto flags = std::make_shared<CommonFlags>();
    CLI::App* sub = cmd->add_subcommand("carmen", "CARMEN log (.clf or .clf.bz2): FLASER scans and ODOM odometry");
    sub->add_option("PATH", o->log, "the .clf or .clf.bz2 log")->required();
    sub->add_option("--range-max", o->range_max_m, "readings at or above this are 'no return' [m]")->capture_default_str();
    sub->add_option("--fov", o->fov_deg, "field of view of the FLASER beams [deg]")->capture_default_str();
    add_common(*sub, *flags, true);
    sub->callback([o, flags] {
      o->common = common_options(*flags);
      print_summary(record::import_carmen(*o), *flags);
    });
  }
  {
    auto o = std::make_shared<record::VictoriaParkOptions>();
    auto flags = std::make_shared<CommonFlags>();
    CLI::App* sub = cmd->add_subcommand("victoria-park", "ACFR Victoria Park: odometry, GPS, per-scan tree detections");
    sub->add_option("PATH", o->dataset_dir, "the folder with vp_odometry.txt, vp_gps.txt, vp_laser_times.txt, "
                                            "vp_tree_detections.txt")
        ->required();
    sub->add_option("--gps-sigma", o->gps_sigma_m, "horizontal GPS sigma per axis [m]")->capture_default_str();
    sub->add_option("--tree-range-sigma", o->tree_range_sigma_m, "tree range sigma [m]")->capture_default_str();
    sub->add_option("--tree-bearing-sigma", o->tree_bearing_sigma_rad, "tree bearing sigma [rad]")->capture_default_str();
    sub->add_flag("--trees-in-laser-frame", o->trees_in_laser_frame,
                  "keep tree positions in the laser frame (default: the rear-axle-centre robot frame)");
    add_common(*sub, *flags, false);
    sub->callback([o, flags] {
      o->common = common_options(*flags);
      print_summary(record::import_victoria_park(*o), *flags);
    });
  }
}

}  // namespace vtb::app
