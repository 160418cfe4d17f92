#include "vtb/experiment/sweep_results.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "vtb/core/error.hpp"
#include "vtb/core/output_path.hpp"

namespace vtb::experiment {

using nlohmann::json;

const char* to_string(RunStatus status) { return status == RunStatus::kOk ? "ok" : "failed"; }

SweepResults SweepResults::for_spec(const SweepSpec& spec) {
  SweepResults r;
  r.sweep_file = spec.path;
  r.description = spec.description;
  r.scenario = spec.scenario_as_written;
  r.duration_s = spec.duration_s;
  r.parameters = spec.parameters;
  r.rank_metric = spec.rank_metric;
  r.goal = spec.goal;
  r.fingerprint = spec.fingerprint();
  r.base_fingerprint = spec.base_fingerprint();
  r.seeds = spec.seeds;
  r.total_runs = spec.sets.size() * spec.seeds.size();
  return r;
}

std::vector<std::string> SweepResults::metric_names() const {
  std::set<std::string> others;
  for (const auto& run : runs) {
    for (const auto& [name, value] : run.metrics) {
      if (name != "wall_time_s" && name != "real_time_factor") others.insert(name);
    }
  }
  std::vector<std::string> names{"wall_time_s", "real_time_factor"};
  names.insert(names.end(), others.begin(), others.end());
  return names;
}

namespace {

void flatten_metrics(const json& j, const std::string& prefix, std::map<std::string, std::optional<double>>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string name = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it->is_number()) out[name] = it->get<double>();
    else if (it->is_null()) out[name] = std::nullopt;
    else if (it->is_object()) flatten_metrics(*it, name, out);
    // strings, arrays: not a metric a sweep can rank or plot
  }
}

std::optional<double> optional_number(const json& j) {
  if (j.is_number()) return j.get<double>();
  return std::nullopt;
}

json optional_json(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string value_text(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

std::string number_text(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return v ? fmt::format("{}", *v) : std::string{};
  return fmt::format("{}", *v);
}

}  // namespace

bool read_summary_metrics(const json& summary, RunRecord& record) {
  if (!summary.is_object() || !summary.contains("metrics") || !summary["metrics"].is_object() ||
      !summary.contains("real_time_factor")) {
    return false;
  }
  record.metrics.clear();
  flatten_metrics(summary["metrics"], "", record.metrics);
  record.metrics["real_time_factor"] = optional_number(summary["real_time_factor"]);
  if (summary.contains("total_wall_time_s")) record.metrics["wall_time_s"] = optional_number(summary["total_wall_time_s"]);
  return true;
}

std::vector<SetRanking> rank_sets(const SweepResults& results) {
  std::vector<SetRanking> sets;
  std::map<std::string, std::vector<double>> values;
  for (const auto& run : results.runs) {
    auto it = std::find_if(sets.begin(), sets.end(), [&](const SetRanking& s) { return s.set_id == run.run.set_id; });
    if (it == sets.end()) {
      SetRanking fresh;
      fresh.set_id = run.run.set_id;
      fresh.parameters = run.parameters;
      sets.push_back(std::move(fresh));
      it = sets.end() - 1;
    }
    ++it->runs;
    if (run.status == RunStatus::kFailed) {
      ++it->failed;
      continue;
    }
    const auto m = run.metrics.find(results.rank_metric);
    if (m != run.metrics.end() && m->second && std::isfinite(*m->second)) {
      ++it->ok;
      values[run.run.set_id].push_back(*m->second);
    }
  }
  const bool minimize = results.goal == Goal::kMinimize;
  for (auto& s : sets) {
    const auto& v = values[s.set_id];
    s.complete = s.failed == 0 && s.ok == results.seeds.size();
    if (v.empty()) continue;
    double sum = 0.0;
    for (const double x : v) sum += x;
    const double mean = sum / static_cast<double>(v.size());
    double sq = 0.0;
    for (const double x : v) sq += (x - mean) * (x - mean);
    s.mean = mean;
    s.std = v.size() > 1 ? std::sqrt(sq / static_cast<double>(v.size() - 1)) : 0.0;
    s.worst = minimize ? *std::max_element(v.begin(), v.end()) : *std::min_element(v.begin(), v.end());
  }
  std::stable_sort(sets.begin(), sets.end(), [minimize](const SetRanking& a, const SetRanking& b) {
    const bool a_ranked = a.complete && a.mean;
    const bool b_ranked = b.complete && b.mean;
    if (a_ranked != b_ranked) return a_ranked;
    if (!a_ranked) {
      if (a.mean.has_value() != b.mean.has_value()) return a.mean.has_value();
      if (!a.mean) return a.set_id < b.set_id;
    }
    const double am = minimize ? *a.mean : -*a.mean;
    const double bm = minimize ? *b.mean : -*b.mean;
    if (am != bm) return am < bm;
    const double aw = minimize ? *a.worst : -*a.worst;
    const double bw = minimize ? *b.worst : -*b.worst;
    if (aw != bw) return aw < bw;
    return a.set_id < b.set_id;
  });
  return sets;
}

std::string results_csv(const SweepResults& results) {
  const auto metrics = results.metric_names();
  std::vector<std::string> header{"id", "set", "seed"};
  header.insert(header.end(), results.parameters.begin(), results.parameters.end());
  header.emplace_back("status");
  header.insert(header.end(), metrics.begin(), metrics.end());
  header.emplace_back("reason");
  header.emplace_back("log");
  std::string csv;
  // Appended piece by piece: `(i ? "," : "") + csv_field(...)` trips GCC 12's -Wrestrict false
  // positive at -O3 (GCC bug 105329).
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (i > 0) csv += ',';
    csv += csv_field(header[i]);
  }
  csv += "\n";
  for (const auto& run : results.runs) {
    std::vector<std::string> row{run.run.id, run.run.set_id, std::to_string(run.run.seed)};
    for (const auto& name : results.parameters) {
      std::string cell;
      for (const auto& [key, value] : run.parameters) {
        if (key == name) cell = value_text(value);
      }
      row.push_back(cell);
    }
    row.emplace_back(to_string(run.status));
    for (const auto& name : metrics) {
      const auto it = run.metrics.find(name);
      row.push_back(it == run.metrics.end() ? std::string{} : number_text(it->second));
    }
    row.push_back(run.reason);
    row.push_back(run.log);
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (i > 0) csv += ',';
      csv += csv_field(row[i]);
    }
    csv += "\n";
  }
  return csv;
}

json to_json(const SweepResults& results) {
  json runs = json::array();
  for (const auto& r : results.runs) {
    json params = json::object();
    json order = json::array();
    for (const auto& [name, value] : r.parameters) {
      params[name] = value;
      order.push_back(name);
    }
    json metrics = json::object();
    for (const auto& [name, value] : r.metrics) metrics[name] = optional_json(value);
    runs.push_back({{"id", r.run.id},
                    {"index", r.run.index},
                    {"set", r.run.set_id},
                    {"set_index", r.run.set_index},
                    {"seed", r.run.seed},
                    {"parameters", params},
                    {"status", to_string(r.status)},
                    {"reason", r.reason},
                    {"log", r.log},
                    {"resumed", r.resumed},
                    {"metrics", metrics}});
  }
  return {{"format", "vtb.sweep/1"},
          {"sweep_file", results.sweep_file},
          {"description", results.description},
          {"scenario", results.scenario},
          {"duration_s", results.duration_s ? json(*results.duration_s) : json(nullptr)},
          {"parameters", results.parameters},
          {"rank", {{"metric", results.rank_metric}, {"goal", results.goal == Goal::kMinimize ? "min" : "max"}}},
          {"fingerprint", results.fingerprint},
          {"base_fingerprint", results.base_fingerprint},
          {"seeds", results.seeds},
          {"total_runs", results.total_runs},
          {"shards", results.shards},
          {"runs", runs}};
}

SweepResults results_from_json(const json& j, const std::string& file) {
  try {
    if (j.value("format", "") != "vtb.sweep/1") throw InputError("not a vtb sweep.json (format vtb.sweep/1)", SourceLocation{file});
    SweepResults r;
    r.sweep_file = j.at("sweep_file").get<std::string>();
    r.description = j.at("description").get<std::string>();
    r.scenario = j.at("scenario").get<std::string>();
    if (j.at("duration_s").is_number()) r.duration_s = j["duration_s"].get<double>();
    r.parameters = j.at("parameters").get<std::vector<std::string>>();
    r.rank_metric = j.at("rank").at("metric").get<std::string>();
    r.goal = j["rank"].at("goal").get<std::string>() == "max" ? Goal::kMaximize : Goal::kMinimize;
    r.fingerprint = j.at("fingerprint").get<std::string>();
    r.base_fingerprint = j.at("base_fingerprint").get<std::string>();
    r.seeds = j.at("seeds").get<std::vector<std::uint64_t>>();
    r.total_runs = j.at("total_runs").get<std::size_t>();
    r.shards = j.at("shards").get<std::vector<std::string>>();
    for (const auto& jr : j.at("runs")) {
      RunRecord rec;
      rec.run.id = jr.at("id").get<std::string>();
      rec.run.index = jr.at("index").get<std::size_t>();
      rec.run.set_id = jr.at("set").get<std::string>();
      rec.run.set_index = jr.at("set_index").get<std::size_t>();
      rec.run.seed = jr.at("seed").get<std::uint64_t>();
      for (const auto& name : r.parameters) {
        if (jr.at("parameters").contains(name)) rec.parameters.emplace_back(name, jr["parameters"][name]);
      }
      rec.status = jr.at("status").get<std::string>() == "ok" ? RunStatus::kOk : RunStatus::kFailed;
      rec.reason = jr.at("reason").get<std::string>();
      rec.log = jr.at("log").get<std::string>();
      rec.resumed = jr.value("resumed", false);
      for (const auto& [name, value] : jr.at("metrics").items()) rec.metrics[name] = optional_number(value);
      r.runs.push_back(std::move(rec));
    }
    return r;
  } catch (const json::exception& e) {
    throw InputError(fmt::format("malformed sweep results: {}", e.what()), SourceLocation{file});
  }
}

SweepResults load_results(const std::filesystem::path& sweep_json) {
  std::ifstream in(sweep_json);
  if (!in) throw InputError(fmt::format("cannot read {}", sweep_json.string()), std::nullopt,
                            "a sweep directory holds sweep.json (written by `vtb sweep`)");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw InputError(fmt::format("not valid JSON: {}", e.what()), SourceLocation{sweep_json.string()});
  }
  return results_from_json(j, sweep_json.string());
}

SweepResults merge_results(const std::vector<SweepResults>& parts) {
  if (parts.empty()) throw InputError("nothing to merge");
  SweepResults merged = parts.front();
  merged.runs.clear();
  merged.shards.clear();
  std::map<std::size_t, RunRecord> by_index;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    const auto& part = parts[p];
    if (part.fingerprint != merged.fingerprint || part.total_runs != merged.total_runs ||
        part.parameters != merged.parameters || part.rank_metric != merged.rank_metric) {
      throw InputError(fmt::format("part {} ({}) comes from a different sweep than part 1 ({}): fingerprint {} vs {}", p + 1,
                                   part.sweep_file, merged.sweep_file, part.fingerprint, merged.fingerprint),
                       std::nullopt, "merge only the shards of one sweep file, run with the same scenario and duration");
    }
    merged.shards.insert(merged.shards.end(), part.shards.begin(), part.shards.end());
    for (const auto& run : part.runs) {
      auto [it, inserted] = by_index.emplace(run.run.index, run);
      if (inserted) continue;
      if (it->second.run.id != run.run.id) {
        throw InputError(fmt::format("run {} is '{}' in one part and '{}' in another", run.run.index, it->second.run.id, run.run.id));
      }
      // The same run in two parts (overlapping shards or a copied directory): prefer a finished one.
      if (it->second.status == RunStatus::kFailed && run.status == RunStatus::kOk) it->second = run;
    }
  }
  for (auto& [index, run] : by_index) merged.runs.push_back(std::move(run));
  return merged;
}

}  // namespace vtb::experiment
