// `vtb world export SCENARIO -o FILE`: the ground-truth landmark catalogue of a scenario's world.

#include <fmt/format.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli_options.hpp"
#include "commands.hpp"
#include "geodetic_mapping.hpp"
#include "modules.hpp"
#include "vtb/board/registry.hpp"
#include "vtb/board/scenario.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/world/landmarks.hpp"
#include "vtb/world/world.hpp"

namespace vtb::app {

namespace {
struct WorldExportOptions {
  std::string scenario;
  std::string output;
  std::optional<std::uint64_t> seed;
  std::vector<std::string> sets;
};
}  // namespace

void add_world_command(CLI::App& app) {
  CLI::App* world = app.add_subcommand("world", "work with a scenario's world");
  world->require_subcommand(1);
  auto o = std::make_shared<WorldExportOptions>();
  CLI::App* cmd = world->add_subcommand(
      "export", "write the world's ground-truth landmark catalogue (CSV or GeoJSON, by the file's extension)");
  cmd->add_option("SCENARIO", o->scenario, "scenario file (YAML) with a 'world' section")->required();
  cmd->add_option("-o,--output", o->output, "output file: .csv, .geojson or .json (folders created)")->required();
  add_seed_option(*cmd, o->seed, "override the scenario's seed (0 .. 2^64-1)");
  cmd->add_option("--set", o->sets, "override a world field: world.<field>=value (repeatable)")
      ->allow_extra_args(false)
      ->take_all();
  cmd->callback([o] {
    Scenario scenario = load_scenario(o->scenario);
    if (o->seed) scenario.seed = *o->seed;
    for (const auto& s : o->sets) add_override(scenario, s);
    for (const auto& a : scenario.overrides) {
      if (a.component != "world") {
        throw InputError(fmt::format("`vtb world export` only takes world.<field> overrides, not '{}.{}'", a.component,
                                     a.param),
                         a.where);
      }
    }
    if (!scenario.world.node.IsDefined() || scenario.world.node.IsNull()) {
      throw InputError("the scenario has no 'world' section", SourceLocation{scenario.path});
    }
    make_output_file_parents(o->output, "landmark catalogue");
    const Registry registry = full_registry();
    const SectionHandler* handler = registry.find_section("world");
    if (handler == nullptr) throw InputError("this build of vtb has no module for the 'world' section");
    Resources resources;
    const auto t0 = std::chrono::steady_clock::now();
    (*handler)(scenario.world, scenario, resources);
    const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto* w = resources.find<const world::World>();
    if (w == nullptr) throw RuntimeError("the world section produced no world");
    world::write_catalogue(o->output, w->catalogue(), geojson_mapping(scenario, *w));
    const auto& c = w->catalogue();
    fmt::print("{}: {} landmarks ({} rocks, {} craters, {} hills, {} trees, {} clutter) from seed {} in {:.2f} s -> {}\n",
               scenario.path, c.size(), c.count(world::ObjectClass::rock), c.count(world::ObjectClass::crater),
               c.count(world::ObjectClass::hill), c.count(world::ObjectClass::tree),
               c.count(world::ObjectClass::clutter), scenario.seed, build_s, o->output);
  });
}

}  // namespace vtb::app
