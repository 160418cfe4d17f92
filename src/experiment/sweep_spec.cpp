#include "vtb/experiment/sweep_spec.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "vtb/board/scenario.hpp"
#include "vtb/board/yaml_input.hpp"
#include "vtb/core/excerpt.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/core/suggest.hpp"

namespace vtb::experiment {

using nlohmann::json;

namespace {

std::uint64_t fnv1a(std::string_view text, std::uint64_t hash = 14695981039346656037ull) {
  for (const char c : text) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 1099511628211ull;
  }
  return hash;
}

/// Parsing context: the file name for locations.
struct Reader {
  std::string file;

  [[nodiscard]] SourceLocation at(const YAML::Node& node) const { return location_of(node, file); }

  [[noreturn]] void fail(const YAML::Node& node, const std::string& message, const std::string& suggestion = {}) const {
    throw InputError(message, at(node), suggestion);
  }

  /// Every key of `map` must be one of `known`.
  void check_keys(const YAML::Node& map, const std::string& what, const std::vector<std::string>& known) const {
    if (!map.IsMap()) fail(map, fmt::format("{} must be a map", what));
    for (const auto& entry : map) {
      const auto key = entry.first.as<std::string>();
      if (std::find(known.begin(), known.end(), key) == known.end()) {
        fail(entry.first, fmt::format("unknown key {} in {}", quote_excerpt(key), what), suggestion_for(key, known));
      }
    }
  }

  [[nodiscard]] double number(const YAML::Node& node, const std::string& what) const {
    const json value = node.IsScalar() ? yaml_to_json(node) : json();
    if (!value.is_number()) fail(node, fmt::format("{} must be a number", what));
    return value.get<double>();
  }

  [[nodiscard]] std::uint64_t count(const YAML::Node& node, const std::string& what) const {
    const json value = node.IsScalar() ? yaml_to_json(node) : json();
    if (!value.is_number_integer() || value.get<std::int64_t>() < 0) {
      fail(node, fmt::format("{} must be a non-negative integer", what));
    }
    return value.get<std::uint64_t>();
  }

  [[nodiscard]] json scalar_value(const YAML::Node& node, const std::string& what) const {
    if (!node.IsScalar()) fail(node, fmt::format("{} must be a single value (number, boolean or string)", what));
    return yaml_to_json(node);
  }

  [[nodiscard]] std::string parameter_name(const YAML::Node& key) const {
    const auto name = key.as<std::string>();
    const auto dot = name.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == name.size()) {
      fail(key, fmt::format("a parameter must be named component.param, not {}", quote_excerpt(name)), "e.g. laser_noise.sigma_m");
    }
    return name;
  }
};

const std::vector<std::string> kTopKeys{"description", "scenario", "duration", "seeds", "timeout", "rank", "parameters"};
const std::vector<std::string> kRankKeys{"metric", "goal"};
const std::vector<std::string> kParameterKeys{"grid", "list", "random", "latin_hypercube"};
const std::vector<std::string> kSampleKeys{"count", "seed", "ranges"};

void note_parameter(SweepSpec& spec, const std::string& name, const SourceLocation& where) {
  if (std::find(spec.parameters.begin(), spec.parameters.end(), name) == spec.parameters.end()) {
    spec.parameters.push_back(name);
    spec.parameter_where.push_back(where);
  }
}

/// Adds sets from `grid: {a: [..], b: [..]}`: the Cartesian product, last key varying fastest.
void read_grid(const Reader& r, const YAML::Node& grid, std::vector<ParameterSet>& sets, SweepSpec& spec) {
  if (!grid.IsMap() || grid.size() == 0) r.fail(grid, "parameters.grid must map component.param to a list of values");
  std::vector<std::pair<std::string, std::vector<json>>> axes;
  for (const auto& entry : grid) {
    const std::string name = r.parameter_name(entry.first);
    if (!entry.second.IsSequence() || entry.second.size() == 0) {
      r.fail(entry.second, fmt::format("grid values of '{}' must be a non-empty list", name), "e.g. [0.01, 0.02]");
    }
    std::vector<json> values;
    for (const auto& v : entry.second) values.push_back(r.scalar_value(v, "a grid value of '" + name + "'"));
    note_parameter(spec, name, r.at(entry.first));
    axes.emplace_back(name, std::move(values));
  }
  std::vector<std::size_t> at(axes.size(), 0);
  while (true) {
    ParameterSet set;
    for (std::size_t i = 0; i < axes.size(); ++i) set.values.emplace_back(axes[i].first, axes[i].second[at[i]]);
    sets.push_back(std::move(set));
    std::size_t k = axes.size();
    while (k > 0) {
      --k;
      if (++at[k] < axes[k].second.size()) break;
      at[k] = 0;
      if (k == 0) return;
    }
  }
}

void read_list(const Reader& r, const YAML::Node& list, std::vector<ParameterSet>& sets, SweepSpec& spec) {
  if (!list.IsSequence() || list.size() == 0) {
    r.fail(list, "parameters.list must be a non-empty list of maps component.param: value");
  }
  for (const auto& item : list) {
    if (!item.IsMap() || item.size() == 0) r.fail(item, "each entry of parameters.list must be a map component.param: value");
    ParameterSet set;
    for (const auto& entry : item) {
      const std::string name = r.parameter_name(entry.first);
      note_parameter(spec, name, r.at(entry.first));
      set.values.emplace_back(name, r.scalar_value(entry.second, "the value of '" + name + "'"));
    }
    sets.push_back(std::move(set));
  }
}

void read_samples(const Reader& r, const YAML::Node& node, bool latin, std::vector<ParameterSet>& sets, SweepSpec& spec) {
  const std::string what = latin ? "parameters.latin_hypercube" : "parameters.random";
  r.check_keys(node, what, kSampleKeys);
  if (!node["count"] || !node["ranges"]) r.fail(node, what + " needs count and ranges", "e.g. {count: 8, seed: 1, ranges: {a.b: [0, 1]}}");
  const auto count = r.count(node["count"], what + ".count");
  if (count == 0) r.fail(node["count"], what + ".count must be at least 1");
  const std::uint64_t seed = node["seed"] ? r.count(node["seed"], what + ".seed") : 1;
  const YAML::Node ranges = node["ranges"];
  if (!ranges.IsMap() || ranges.size() == 0) r.fail(ranges, what + ".ranges must map component.param to [low, high]");
  struct Range {
    std::string name;
    double low, high;
    bool integer;
  };
  std::vector<Range> dims;
  for (const auto& entry : ranges) {
    const std::string name = r.parameter_name(entry.first);
    const YAML::Node& bounds = entry.second;
    const bool integer = bounds.IsSequence() && bounds.size() == 3 && bounds[2].IsScalar() && bounds[2].as<std::string>() == "int";
    if (!bounds.IsSequence() || (bounds.size() != 2 && !integer)) {
      r.fail(bounds, fmt::format("the range of '{}' must be [low, high] (real values) or [low, high, int] (integers)", name));
    }
    const json lo = r.scalar_value(bounds[0], "a range bound");
    const json hi = r.scalar_value(bounds[1], "a range bound");
    if (!lo.is_number() || !hi.is_number()) r.fail(bounds, fmt::format("the range of '{}' must hold two numbers", name));
    if (!(lo.get<double>() < hi.get<double>())) r.fail(bounds, fmt::format("the range of '{}' needs low < high", name));
    if (integer && (!lo.is_number_integer() || !hi.is_number_integer())) {
      r.fail(bounds, fmt::format("an integer range of '{}' needs integer bounds", name));
    }
    note_parameter(spec, name, r.at(entry.first));
    dims.push_back({name, lo.get<double>(), hi.get<double>(), integer});
  }
  const auto points = unit_samples(count, dims.size(), seed, latin);
  for (const auto& p : points) {
    ParameterSet set;
    for (std::size_t d = 0; d < dims.size(); ++d) {
      const Range& range = dims[d];
      if (range.integer) {
        // Integer ranges include both bounds: [low, high] cut into high-low+1 equal cells.
        const double cells = range.high - range.low + 1.0;
        const auto v = static_cast<std::int64_t>(std::min(range.low + std::floor(p[d] * cells), range.high));
        set.values.emplace_back(range.name, v);
      } else {
        set.values.emplace_back(range.name, range.low + p[d] * (range.high - range.low));
      }
    }
    sets.push_back(std::move(set));
  }
}

}  // namespace

std::string ParameterSet::id() const {
  std::uint64_t hash = fnv1a("vtb.sweep.set");
  for (const auto& [name, value] : values) hash = fnv1a(name + "=" + value.dump() + ";", hash);
  return fmt::format("p{:012x}", (hash ^ (hash >> 48)) & 0xffffffffffffull);
}

std::vector<std::string> ParameterSet::assignments() const {
  std::vector<std::string> out;
  for (const auto& [name, value] : values) out.push_back(name + "=" + value.dump());
  return out;
}

void SweepSpec::validate() const {
  if (scenario.empty()) throw InputError("a sweep needs a base scenario", SourceLocation{path});
  if (sets.empty()) throw InputError("a sweep needs at least one parameter set", SourceLocation{path});
  if (seeds.empty()) throw InputError("a sweep needs at least one seed", SourceLocation{path});
  if (rank_metric.empty()) throw InputError("a sweep needs rank.metric", SourceLocation{path});
  if (!(timeout_s >= 0.0)) throw InputError("timeout must be >= 0 seconds", SourceLocation{path});
  if (duration_s && !(*duration_s > 0.0)) throw InputError("duration must be > 0 seconds", SourceLocation{path});
}

std::string SweepSpec::base_fingerprint() const {
  // A missing scenario hashes as empty (the run reports it); anything else must be a regular file.
  std::error_code ec;
  const std::string content = std::filesystem::exists(scenario, ec) ? read_input_file(scenario, "scenario file") : "";
  std::uint64_t hash = fnv1a(content);
  hash = fnv1a(duration_s ? fmt::format("duration={}", *duration_s) : std::string("duration=scenario"), hash);
  return fmt::format("{:016x}", hash);
}

std::string SweepSpec::fingerprint() const {
  std::uint64_t hash = fnv1a(base_fingerprint());
  for (const auto& run : expand_runs(*this)) hash = fnv1a(run.id + ";", hash);
  return fmt::format("{:016x}", hash);
}

SweepSpec parse_sweep(const std::string& text, const std::filesystem::path& path) {
  const Reader r{path.string()};
  YAML::Node root;
  try {
    root = load_yaml(text, r.file);  // unique keys, bounded aliases and depth
  } catch (const InputError& e) {
    constexpr std::string_view kSyntax = "YAML syntax error: ";
    if (!std::string_view(e.message()).starts_with(kSyntax)) throw;  // a duplicate key, a limit
    std::string message = "not valid YAML: ";
    message += std::string_view(e.message()).substr(kSyntax.size());
    throw InputError(message, e.where(), e.suggestion());
  }
  if (!root.IsMap()) throw InputError("a sweep file must be a YAML map", SourceLocation{r.file});
  r.check_keys(root, "the sweep file", kTopKeys);

  SweepSpec spec;
  spec.path = r.file;
  if (root["description"]) spec.description = root["description"].as<std::string>();
  if (!root["scenario"] || !root["scenario"].IsScalar()) {
    r.fail(root, "a sweep needs `scenario:` (the base scenario file, relative to the sweep file)");
  }
  spec.scenario_as_written = root["scenario"].as<std::string>();
  spec.scenario = std::filesystem::path(spec.scenario_as_written).is_absolute()
                      ? std::filesystem::path(spec.scenario_as_written)
                      : (path.parent_path() / spec.scenario_as_written).lexically_normal();
  if (!std::filesystem::is_regular_file(spec.scenario)) {
    r.fail(root["scenario"], fmt::format("the base scenario '{}' does not exist", spec.scenario.string()),
           "the path is relative to the sweep file's folder");
  }
  if (root["duration"]) {
    spec.duration_s = r.number(root["duration"], "duration");
    if (!(*spec.duration_s > 0.0)) r.fail(root["duration"], "duration must be > 0 seconds");
  }
  if (root["timeout"]) {
    spec.timeout_s = r.number(root["timeout"], "timeout");
    if (!(spec.timeout_s >= 0.0)) r.fail(root["timeout"], "timeout must be >= 0 seconds (0 = no limit)");
  }
  if (const YAML::Node seeds = root["seeds"]) {
    if (!seeds.IsSequence() || seeds.size() == 0) r.fail(seeds, "seeds must be a non-empty list of integers", "e.g. [1, 2, 3]");
    spec.seeds.clear();
    std::set<std::uint64_t> seen;
    for (const auto& s : seeds) {
      const auto seed = r.count(s, "a seed");
      if (!seen.insert(seed).second) r.fail(s, fmt::format("seed {} is listed twice", seed));
      spec.seeds.push_back(seed);
    }
  }
  const YAML::Node rank = root["rank"];
  if (!rank) r.fail(root, "a sweep needs `rank: {metric: NAME, goal: min|max}`");
  if (rank.IsScalar()) {
    spec.rank_metric = rank.as<std::string>();
  } else {
    r.check_keys(rank, "rank", kRankKeys);
    if (!rank["metric"] || !rank["metric"].IsScalar()) r.fail(rank, "rank needs metric: NAME (a key of summary.json's metrics)");
    spec.rank_metric = rank["metric"].as<std::string>();
    if (const YAML::Node goal = rank["goal"]) {
      const auto g = goal.as<std::string>();
      if (g == "min") spec.goal = Goal::kMinimize;
      else if (g == "max") spec.goal = Goal::kMaximize;
      else r.fail(goal, fmt::format("rank.goal must be min or max, not {}", quote_excerpt(g)), suggestion_for(g, {"min", "max"}));
    }
  }

  const YAML::Node params = root["parameters"];
  if (!params) r.fail(root, "a sweep needs `parameters:` (grid, list, random or latin_hypercube)");
  r.check_keys(params, "parameters", kParameterKeys);
  if (params.size() == 0) r.fail(params, "parameters needs grid, list, random or latin_hypercube");
  std::vector<ParameterSet> sets;
  if (params["grid"]) read_grid(r, params["grid"], sets, spec);
  if (params["list"]) read_list(r, params["list"], sets, spec);
  if (params["random"]) read_samples(r, params["random"], false, sets, spec);
  if (params["latin_hypercube"]) read_samples(r, params["latin_hypercube"], true, sets, spec);
  // Put each set's values in the order of spec.parameters (ids and columns do not depend on the
  // order keys were written in one entry) and drop repeated sets.
  std::set<std::string> seen;
  std::map<std::string, std::string> id_of;  // set id -> its assignments (collisions are errors, not merges)
  for (auto& set : sets) {
    std::vector<std::pair<std::string, json>> ordered;
    for (const auto& name : spec.parameters) {
      for (const auto& v : set.values) {
        if (v.first == name) ordered.push_back(v);
      }
    }
    set.values = std::move(ordered);
    std::string canonical;
    for (const auto& a : set.assignments()) canonical += a + ";";
    const auto [it, fresh] = id_of.emplace(set.id(), canonical);
    if (!fresh && it->second != canonical) {
      throw InputError(fmt::format("two parameter sets hash to the same id {} ({} and {})", it->first, it->second, canonical),
                       SourceLocation{r.file}, "change one value slightly");
    }
    if (seen.insert(canonical).second) spec.sets.push_back(std::move(set));
  }
  spec.validate();
  return spec;
}

SweepSpec load_sweep(const std::filesystem::path& path) {
  return parse_sweep(read_input_file(path, "sweep file"), path);
}

std::vector<RunSpec> expand_runs(const SweepSpec& spec) {
  std::vector<RunSpec> runs;
  for (std::size_t s = 0; s < spec.sets.size(); ++s) {
    const std::string set_id = spec.sets[s].id();
    for (const auto seed : spec.seeds) {
      RunSpec run;
      run.index = runs.size();
      run.set_index = s;
      run.set_id = set_id;
      run.seed = seed;
      run.id = fmt::format("{}-s{}", set_id, seed);
      runs.push_back(std::move(run));
    }
  }
  return runs;
}

std::string Shard::to_string() const { return fmt::format("{}/{}", index, count); }

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  const std::string hint = "--shard I/N with 0 <= I < N, e.g. --shard 0/4";
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    std::size_t used_i = 0;
    std::size_t used_n = 0;
    const std::string i_text = text.substr(0, slash);
    const std::string n_text = text.substr(slash + 1);
    const long long i = std::stoll(i_text, &used_i);
    const long long n = std::stoll(n_text, &used_n);
    if (used_i != i_text.size() || used_n != n_text.size() || n < 1 || i < 0 || i >= n) throw std::invalid_argument("range");
    return Shard{static_cast<std::size_t>(i), static_cast<std::size_t>(n)};
  } catch (const std::logic_error&) {
    throw InputError(fmt::format("bad shard '{}'", text), std::nullopt, hint);
  }
}

std::vector<std::vector<double>> unit_samples(std::size_t count, std::size_t dims, std::uint64_t seed,
                                              bool latin_hypercube) {
  std::mt19937_64 engine(seed);
  // 53 random bits -> [0, 1): the same on every standard library (unlike uniform_real_distribution).
  const auto uniform = [&engine] { return static_cast<double>(engine() >> 11) * 0x1.0p-53; };
  std::vector<std::vector<double>> points(count, std::vector<double>(dims, 0.0));
  for (std::size_t d = 0; d < dims; ++d) {
    std::vector<std::size_t> strata(count);
    std::iota(strata.begin(), strata.end(), 0);
    if (latin_hypercube) {
      for (std::size_t i = count; i > 1; --i) std::swap(strata[i - 1], strata[engine() % i]);  // Fisher-Yates
    }
    for (std::size_t i = 0; i < count; ++i) {
      points[i][d] = latin_hypercube ? (static_cast<double>(strata[i]) + uniform()) / static_cast<double>(count) : uniform();
    }
  }
  return points;
}

}  // namespace vtb::experiment
