#include "vtb/experiment/sweep_html.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "vtb/core/version.hpp"
#include "vtb/experiment/svg_plot.hpp"  // nice_ticks, xml_escape (core)

namespace vtb::experiment {

using nlohmann::json;

namespace {

std::string number(double v) { return fmt::format("{:.6g}", v); }

/// [low, high] padded by 5 %, or widened around a single value.
std::pair<double, double> padded_range(double low, double high) {
  if (!(high > low)) {
    const double pad = low == 0.0 ? 1.0 : std::abs(low) * 0.1;
    return {low - pad, high + pad};
  }
  const double pad = (high - low) * 0.05;
  return {low - pad, high + pad};
}

}  // namespace

std::string scatter_svg(const ScatterPlot& plot) {
  constexpr double kWidth = 420, kHeight = 300, kLeft = 70, kRight = 16, kTop = 30, kBottom = 48;
  const double plot_w = kWidth - kLeft - kRight;
  const double plot_h = kHeight - kTop - kBottom;
  const bool categorical = !plot.x_categories.empty();

  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  for (const auto& p : plot.points) {
    x_lo = std::min(x_lo, p.x);
    x_hi = std::max(x_hi, p.x);
    y_lo = std::min(y_lo, p.y);
    y_hi = std::max(y_hi, p.y);
  }
  if (plot.points.empty()) x_lo = x_hi = y_lo = y_hi = 0.0;
  if (categorical) {
    x_lo = -0.5;
    x_hi = static_cast<double>(plot.x_categories.size()) - 0.5;
  } else {
    std::tie(x_lo, x_hi) = padded_range(x_lo, x_hi);
  }
  std::tie(y_lo, y_hi) = padded_range(y_lo, y_hi);
  const auto sx = [&](double x) { return kLeft + (x - x_lo) / (x_hi - x_lo) * plot_w; };
  const auto sy = [&](double y) { return kTop + plot_h - (y - y_lo) / (y_hi - y_lo) * plot_h; };

  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"scatter\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "role=\"img\" aria-label=\"{2}\">\n",
      kWidth, kHeight, xml_escape(plot.title));
  svg += fmt::format("<text x=\"{}\" y=\"18\" text-anchor=\"middle\" class=\"title\">{}</text>\n", kLeft + plot_w / 2,
                     xml_escape(plot.title));
  svg += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" class=\"frame\"/>\n", kLeft, kTop, plot_w, plot_h);
  // y ticks and grid
  for (const double t : nice_ticks(y_lo, y_hi)) {
    const double y = sy(t);
    svg += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" class=\"grid\"/>", kLeft, y, kLeft + plot_w, y);
    svg += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" class=\"axis\"/>", kLeft - 5, y, kLeft, y);
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\" class=\"tick\">{}</text>\n", kLeft - 8, y + 4,
                       number(t));
  }
  // x ticks
  std::vector<std::pair<double, std::string>> x_ticks;
  if (categorical) {
    for (std::size_t i = 0; i < plot.x_categories.size(); ++i) x_ticks.emplace_back(static_cast<double>(i), plot.x_categories[i]);
  } else {
    for (const double t : nice_ticks(x_lo, x_hi)) x_ticks.emplace_back(t, number(t));
  }
  for (const auto& [t, label] : x_ticks) {
    const double x = sx(t);
    svg += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" class=\"axis\"/>", x, kTop + plot_h, x,
                       kTop + plot_h + 5);
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\" class=\"tick\">{}</text>\n", x,
                       kTop + plot_h + 18, xml_escape(label));
  }
  svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\" class=\"label\">{}</text>\n", kLeft + plot_w / 2,
                     kHeight - 8, xml_escape(plot.x_label));
  svg += fmt::format("<text x=\"14\" y=\"{0:.1f}\" text-anchor=\"middle\" class=\"label\" transform=\"rotate(-90 14 {0:.1f})\">{1}</text>\n",
                     kTop + plot_h / 2, xml_escape(plot.y_label));
  // Points: the others first, the highlighted ones on top.
  for (const bool highlighted : {false, true}) {
    for (const auto& p : plot.points) {
      if (p.highlight != highlighted) continue;
      svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{}\" class=\"{}\"><title>{}</title></circle>\n", sx(p.x),
                         sy(p.y), highlighted ? 5 : 4, highlighted ? "pt best" : "pt", xml_escape(p.tooltip));
    }
  }
  if (plot.points.empty()) {
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\" class=\"label\">no finished runs</text>\n",
                       kLeft + plot_w / 2, kTop + plot_h / 2);
  }
  return svg + "</svg>\n";
}

namespace {

std::string value_text(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

std::string optional_text(const std::optional<double>& v) { return v ? number(*v) : std::string("–"); }

const json* parameter_value(const RunRecord& run, const std::string& name) {
  for (const auto& [key, value] : run.parameters) {
    if (key == name) return &value;
  }
  return nullptr;
}

constexpr const char* kStyle = R"(
body { font-family: system-ui, sans-serif; margin: 24px; color: #222; max-width: 1400px; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; }
table { border-collapse: collapse; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: right; }
th { background: #f0f0f0; } td.text, th.text { text-align: left; }
tr.best td { background: #fff1d6; font-weight: 600; }
tr.incomplete td { color: #999; }
.meta td { text-align: left; }
.plots { display: flex; flex-wrap: wrap; gap: 12px; }
svg.scatter { background: #fff; border: 1px solid #ddd; }
svg .title { font-size: 13px; font-weight: 600; }
svg .tick { font-size: 10px; fill: #444; }
svg .label { font-size: 11px; fill: #222; }
svg .frame { fill: none; stroke: #888; }
svg .grid { stroke: #eee; }
svg .axis { stroke: #888; }
svg .pt { fill: #3b6fb6; fill-opacity: 0.75; }
svg .pt.best { fill: #e8890c; fill-opacity: 1; stroke: #7a4500; }
.key span { display: inline-block; width: 10px; height: 10px; border-radius: 5px; margin: 0 4px 0 12px; }
)";

}  // namespace

std::string sweep_html(const SweepResults& results) {
  const auto ranking = rank_sets(results);
  std::size_t ok = 0, failed = 0;
  for (const auto& r : results.runs) (r.status == RunStatus::kOk ? ok : failed)++;
  const SetRanking* best = !ranking.empty() && ranking.front().complete && ranking.front().mean ? &ranking.front() : nullptr;
  const std::string goal = results.goal == Goal::kMinimize ? "min" : "max";

  std::string h = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += fmt::format("<title>vtb sweep: {}</title>\n<style>{}</style>\n</head>\n<body>\n", xml_escape(results.sweep_file), kStyle);
  h += fmt::format("<h1>Sweep {}</h1>\n", xml_escape(results.sweep_file));
  if (!results.description.empty()) h += fmt::format("<p>{}</p>\n", xml_escape(results.description));
  std::string seeds;
  for (const auto s : results.seeds) seeds += (seeds.empty() ? "" : ", ") + std::to_string(s);
  std::string shards;
  for (const auto& s : results.shards) shards += (shards.empty() ? "" : ", ") + s;
  h += "<table class=\"meta\">\n";
  h += fmt::format("<tr><th class=\"text\">base scenario</th><td>{}</td></tr>\n", xml_escape(results.scenario));
  h += fmt::format("<tr><th class=\"text\">duration</th><td>{}</td></tr>\n",
                   results.duration_s ? number(*results.duration_s) + " s" : std::string("the scenario's"));
  h += fmt::format("<tr><th class=\"text\">seeds</th><td>{}</td></tr>\n", seeds);
  h += fmt::format("<tr><th class=\"text\">runs</th><td>{} ok, {} failed, {} of {} in these results</td></tr>\n", ok, failed,
                   results.runs.size(), results.total_runs);
  h += fmt::format("<tr><th class=\"text\">shards</th><td>{}</td></tr>\n", xml_escape(shards));
  h += fmt::format("<tr><th class=\"text\">ranked by</th><td>{} ({})</td></tr>\n", xml_escape(results.rank_metric), goal);
  h += fmt::format("<tr><th class=\"text\">made by</th><td>vtb {} (git {})</td></tr>\n</table>\n", version(), git_revision());

  // Ranking
  h += fmt::format("<h2>Parameter sets ranked by {} ({}, over {} seed{})</h2>\n", xml_escape(results.rank_metric),
                   goal == "min" ? "smallest mean first" : "largest mean first", results.seeds.size(),
                   results.seeds.size() == 1 ? "" : "s");
  if (best != nullptr) {
    h += fmt::format("<p id=\"best\">Best set: <b>{}</b>", best->set_id);
    for (const auto& [name, value] : best->parameters) h += fmt::format(", {} = {}", xml_escape(name), xml_escape(value_text(value)));
    h += fmt::format(" (mean {} = {}).</p>\n", xml_escape(results.rank_metric), number(*best->mean));
  } else {
    h += "<p id=\"best\">No set finished all its seeds with the metric; no best set.</p>\n";
  }
  h += "<table class=\"ranking\">\n<tr><th>rank</th><th class=\"text\">set</th>";
  for (const auto& p : results.parameters) h += fmt::format("<th>{}</th>", xml_escape(p));
  h += fmt::format("<th>ok / seeds</th><th>failed</th><th>mean</th><th>std</th><th>worst ({})</th></tr>\n",
                   goal == "min" ? "max" : "min");
  for (std::size_t i = 0; i < ranking.size(); ++i) {
    const auto& s = ranking[i];
    const bool is_best = best != nullptr && i == 0;
    h += fmt::format("<tr class=\"{}\"><td>{}</td><td class=\"text\">{}{}</td>", is_best ? "best" : (s.complete ? "" : "incomplete"),
                     s.complete && s.mean ? std::to_string(i + 1) : "–", s.set_id, is_best ? " ★ best" : "");
    for (const auto& p : results.parameters) {
      std::string cell;
      for (const auto& [name, value] : s.parameters) {
        if (name == p) cell = value_text(value);
      }
      h += fmt::format("<td>{}</td>", xml_escape(cell));
    }
    h += fmt::format("<td>{} / {}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n", s.ok, results.seeds.size(), s.failed,
                     optional_text(s.mean), optional_text(s.std), optional_text(s.worst));
  }
  h += "</table>\n";

  // Failed runs
  if (failed > 0) {
    h += fmt::format("<h2>Failed runs ({})</h2>\n<table class=\"failed\">\n<tr><th class=\"text\">run</th><th>seed</th>"
                     "<th class=\"text\">reason</th><th class=\"text\">log</th></tr>\n",
                     failed);
    for (const auto& r : results.runs) {
      if (r.status != RunStatus::kFailed) continue;
      h += fmt::format("<tr><td class=\"text\">{}</td><td>{}</td><td class=\"text\">{}</td><td class=\"text\"><a href=\"{}\">{}</a></td></tr>\n",
                       r.run.id, r.run.seed, xml_escape(r.reason), xml_escape(r.log), xml_escape(r.log));
    }
    h += "</table>\n";
  }

  // Plots: every metric against every varied parameter.
  h += "<h2>Metrics against parameters</h2>\n<p class=\"key\">one point per finished run<span style=\"background:#3b6fb6\"></span>"
       "other sets<span style=\"background:#e8890c\"></span>the best set</p>\n<div class=\"plots\">\n";
  // The rank metric's plots first.
  std::vector<std::string> plotted{results.rank_metric};
  for (const auto& m : results.metric_names()) {
    if (m != results.rank_metric) plotted.push_back(m);
  }
  for (const auto& metric : plotted) {
    for (const auto& param : results.parameters) {
      ScatterPlot plot;
      plot.title = metric + " vs " + param;
      plot.x_label = param;
      plot.y_label = metric;
      bool numeric = true;
      std::vector<std::string> categories;
      for (const auto& r : results.runs) {
        if (const json* v = parameter_value(r, param)) {
          if (!v->is_number()) numeric = false;
          const std::string text = value_text(*v);
          if (std::find(categories.begin(), categories.end(), text) == categories.end()) categories.push_back(text);
        }
      }
      if (!numeric) plot.x_categories = categories;
      for (const auto& r : results.runs) {
        const json* v = parameter_value(r, param);
        const auto m = r.metrics.find(metric);
        if (v == nullptr || r.status != RunStatus::kOk || m == r.metrics.end() || !m->second || !std::isfinite(*m->second)) continue;
        ScatterPoint p;
        p.x = numeric ? v->get<double>()
                      : static_cast<double>(std::find(categories.begin(), categories.end(), value_text(*v)) - categories.begin());
        p.y = *m->second;
        p.highlight = best != nullptr && r.run.set_id == best->set_id;
        p.tooltip = fmt::format("{} (seed {}): {} = {}, {} = {}", r.run.id, r.run.seed, param, value_text(*v), metric, number(p.y));
        plot.points.push_back(std::move(p));
      }
      h += scatter_svg(plot);
    }
  }
  h += "</div>\n";

  // Every run
  const auto metrics = results.metric_names();
  h += fmt::format("<h2>All runs ({})</h2>\n<details><summary>table</summary>\n<table class=\"runs\">\n<tr><th class=\"text\">run</th><th>seed</th>",
                   results.runs.size());
  for (const auto& p : results.parameters) h += fmt::format("<th>{}</th>", xml_escape(p));
  h += "<th>status</th>";
  for (const auto& m : metrics) h += fmt::format("<th>{}</th>", xml_escape(m));
  h += "</tr>\n";
  for (const auto& r : results.runs) {
    h += fmt::format("<tr><td class=\"text\">{}</td><td>{}</td>", r.run.id, r.run.seed);
    for (const auto& p : results.parameters) {
      const json* v = parameter_value(r, p);
      h += fmt::format("<td>{}</td>", v ? xml_escape(value_text(*v)) : "");
    }
    h += fmt::format("<td>{}</td>", to_string(r.status));
    for (const auto& m : metrics) {
      const auto it = r.metrics.find(m);
      h += fmt::format("<td>{}</td>", it == r.metrics.end() ? "" : optional_text(it->second));
    }
    h += "</tr>\n";
  }
  h += "</table>\n</details>\n</body>\n</html>\n";
  return h;
}

}  // namespace vtb::experiment
