#include "vtb/experiment/report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "vtb/core/base64.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/geometry.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/experiment/network_svg.hpp"
#include "vtb/experiment/svg_plot.hpp"
#include "vtb/world/world.hpp"

namespace vtb::experiment {
namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Colours: ground truth black, estimate red, GPS grey, odometry blue; landmark classes cycle.
constexpr const char* kTruth = "#111111";
constexpr const char* kEstimate = "#d62728";
constexpr const char* kGps = "#8c8c8c";
constexpr const char* kOdometry[] = {"#1f77b4", "#17becf", "#9467bd"};
const std::map<std::string, std::string, std::less<>> kClassColour{
    {"tree", "#2ca02c"}, {"rock", "#8c564b"}, {"crater", "#7f7f7f"}, {"hill", "#bcbd22"}, {"landmark", "#ff7f0e"}};
constexpr const char* kOtherColours[] = {"#e377c2", "#ff7f0e", "#17becf", "#9467bd", "#bcbd22"};

std::string class_colour(const std::string& cls, std::map<std::string, std::string>& assigned) {
  if (const auto it = kClassColour.find(cls); it != kClassColour.end()) return it->second;
  if (const auto it = assigned.find(cls); it != assigned.end()) return it->second;
  const std::string c = kOtherColours[assigned.size() % std::size(kOtherColours)];
  assigned.emplace(cls, c);
  return c;
}

bool is_localization(const std::string& component_type) { return component_type.rfind("localization.", 0) == 0; }

std::string format_value(const json& v) {
  if (v.is_null()) return "—";
  if (v.is_number_float()) {
    const double d = v.get<double>();
    return fmt::format("{:.5g}", d);
  }
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

/// Odometry poses moved into the map frame so that the first one coincides with the truth there.
std::vector<TracePose> dead_reckoning(const std::vector<TracePose>& odom, const std::vector<TruthPose2>& truth) {
  std::vector<TracePose> out;
  for (std::size_t i = 0; i < odom.size(); ++i) {
    const auto t0 = interpolate(truth, odom[i].t_s);
    if (!t0) continue;
    const Pose2 T_map_robot{t0->x_m, t0->y_m, t0->heading_rad};
    const Pose2 T_odom_robot{odom[i].x, odom[i].y, odom[i].heading};
    const Pose2 T_map_odom = T_map_robot * T_odom_robot.inverse();
    for (std::size_t j = i; j < odom.size(); ++j) {
      const Pose2 p = T_map_odom * Pose2{odom[j].x, odom[j].y, odom[j].heading};
      out.push_back({odom[j].t_s, p.x, p.y, p.theta});
    }
    break;
  }
  return out;
}

std::string table(const std::vector<std::pair<std::string, std::string>>& rows) {
  std::string out = "<table class=\"kv\">";
  for (const auto& [k, v] : rows) out += fmt::format("<tr><th>{}</th><td>{}</td></tr>", xml_escape(k), xml_escape(v));
  return out + "</table>";
}

void split_xy(const std::vector<TracePose>& p, std::vector<double>& x, std::vector<double>& y) {
  x.clear();
  y.clear();
  for (const auto& s : p) {
    x.push_back(s.x);
    y.push_back(s.y);
  }
}
void split_xy(const std::vector<TruthPose2>& p, std::vector<double>& x, std::vector<double>& y) {
  x.clear();
  y.clear();
  for (const auto& s : p) {
    x.push_back(s.x_m);
    y.push_back(s.y_m);
  }
}

std::string trajectory_plot(const ReportInputs& in, const RunTrace& trace) {
  SvgPlot plot({.title = "Trajectory over the map", .x_label = "x [m] (map frame)", .y_label = "y [m]",
                .width_px = 900, .height_px = 640, .equal_aspect = true});
  // Ranges: the trajectory with a margin, not the whole world (a 200 m stand would hide the path).
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  const auto grow = [&](double x, double y) {
    if (!std::isfinite(x) || !std::isfinite(y)) return;
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  };
  for (const auto& p : trace.truth) grow(p.x_m, p.y_m);
  if (const auto* est = estimate_series(trace))
    for (const auto& f : est->samples)
      if (f.status == 3) grow(f.x, f.y);
  if (!(x0 <= x1))
    for (const auto& l : in.map) grow(l.x, l.y);
  const bool have_range = x0 <= x1;
  const double margin = have_range ? std::max(10.0, 0.1 * std::max(x1 - x0, y1 - y0)) : 0.0;
  const auto inside = [&](double x, double y) {
    return !have_range || (x >= x0 - margin && x <= x1 + margin && y >= y0 - margin && y <= y1 + margin);
  };
  if (have_range) {
    // The view is the trajectory and its surroundings; the terrain picture is clipped to it.
    plot.set_range(x0 - margin, x1 + margin, y0 - margin, y1 + margin);
  }
  if (in.terrain) plot.image(in.terrain->data_uri, in.terrain->min_x, in.terrain->min_y, in.terrain->max_x, in.terrain->max_y, 0.9);

  // Map landmarks by class (sized by their diameter).
  std::map<std::string, std::vector<const ReportLandmark*>> by_class;
  for (const auto& l : in.map)
    if (inside(l.x, l.y)) by_class[l.landmark_class].push_back(&l);
  std::map<std::string, std::string> assigned;
  for (const auto& [cls, items] : by_class) {
    std::vector<double> x, y, d;
    for (const auto* l : items) x.push_back(l->x), y.push_back(l->y), d.push_back(l->diameter);
    plot.scatter(fmt::format("{} ({}, {})", cls, in.map_source.empty() ? "map" : in.map_source, items.size()), x, y,
                 class_colour(cls, assigned), 1.6, d);
  }
  // Detections, placed with the true pose at their time.
  std::size_t shown = 0;
  for (const auto& series : trace.detections) {
    std::vector<double> x, y;
    for (const auto& d : series.samples) {
      const auto T = interpolate(trace.truth, d.t_s);
      if (!T) continue;
      const Vec2 p = Pose2{T->x_m, T->y_m, T->heading_rad} * Vec2{d.x_robot, d.y_robot};
      x.push_back(p.x());
      y.push_back(p.y());
    }
    if (x.empty()) continue;
    plot.scatter(fmt::format("detections {}", series.topic), x, y, kOtherColours[shown++ % std::size(kOtherColours)],
                 1.8, {}, true);
  }
  std::vector<double> x, y;
  for (const auto& series : trace.fixes) {
    if (is_localization(series.component_type)) continue;
    x.clear(), y.clear();
    for (const auto& f : series.samples)
      if (f.status != 0) x.push_back(f.x), y.push_back(f.y);
    if (!x.empty()) plot.scatter(fmt::format("GPS {}", series.topic), x, y, kGps, 1.2);
  }
  std::size_t k = 0;
  for (const auto& series : trace.odometry) {
    const auto dr = dead_reckoning(series.samples, trace.truth);
    if (dr.empty()) continue;
    split_xy(dr, x, y);
    plot.line(fmt::format("dead reckoning {}", series.topic), x, y, kOdometry[k++ % std::size(kOdometry)], 1.2, true);
  }
  split_xy(trace.truth, x, y);
  if (!x.empty()) plot.line("ground truth", x, y, kTruth, 1.8);
  for (const auto& series : trace.fixes) {
    if (!is_localization(series.component_type)) continue;
    x.clear(), y.clear();
    for (const auto& f : series.samples) {
      // Break the line where the filter is not converged (no estimate worth drawing).
      x.push_back(f.status == 3 ? f.x : kNaN);
      y.push_back(f.status == 3 ? f.y : kNaN);
    }
    plot.line(fmt::format("Visual GPS {}", series.topic), x, y, kEstimate, 1.6);
  }
  if (!trace.truth.empty()) plot.highlight("start", trace.truth.front().x_m, trace.truth.front().y_m, "#ffd700");
  return plot.render();
}

/// Periods (t0, t1) where the estimate series is not in status "estimate".
std::vector<std::pair<double, double>> unconverged_periods(const TraceSeries<TraceFix>& series) {
  std::vector<std::pair<double, double>> out;
  bool open = false;
  double since = 0.0;
  for (const auto& f : series.samples) {
    if (f.status != 3 && !open) {
      open = true;
      since = f.t_s;
    }
    if (f.status == 3 && open) {
      out.emplace_back(since, f.t_s);
      open = false;
    }
  }
  if (open) out.emplace_back(since, series.samples.back().t_s);
  return out;
}

std::string error_plots(const RunTrace& trace, const std::vector<ErrorRow>& rows) {
  const auto* est = estimate_series(trace);
  const std::string of = est ? " — " + est->topic : std::string();
  SvgPlot pos({.title = "Position error against ground truth" + of, .x_label = "sim time [s]", .y_label = "error [m]",
               .width_px = 900, .height_px = 300, .y_from_zero = true});
  SvgPlot head({.title = "Heading error" + of, .x_label = "sim time [s]", .y_label = "error [deg]", .width_px = 900,
                .height_px = 240});
  std::vector<double> t, e, h, s;
  for (const auto& r : rows) {
    t.push_back(r.t_s);
    e.push_back(r.error_m);
    h.push_back(r.heading_error_rad * 180.0 / std::numbers::pi);
    const double var = 0.5 * (r.estimate.cov_xx + r.estimate.cov_yy);
    s.push_back(var > 0 ? 2.0 * std::sqrt(var) : kNaN);
  }
  if (est && is_localization(est->component_type)) {
    bool first = true;
    for (const auto& [a, b] : unconverged_periods(*est)) {
      pos.band(a, b, "#ff7f0e", 0.15, first ? "not converged" : "");
      head.band(a, b, "#ff7f0e", 0.15);
      first = false;
    }
  }
  pos.line("2σ reported (mean of x, y)", t, s, "#9467bd", 1.0, true);
  pos.line("position error", t, e, kEstimate, 1.4);
  head.line("heading error", t, h, kEstimate, 1.2);
  const bool any_heading = std::any_of(h.begin(), h.end(), [](double v) { return std::isfinite(v); });
  return pos.render() + (any_heading ? head.render() : std::string());
}

// Under the error plot: what the localization said when (searching grey, ambiguous orange,
// converged green), from the statistics' "state" (each sample holds until the next).
std::string state_timeline(const RunTrace& trace) {
  std::string out;
  for (const auto& series : trace.statistics) {
    const auto it = series.fields.find("state");
    if (it == series.fields.end() || it->second.size() < 2) continue;
    const auto& v = it->second;
    SvgPlot plot({.title = fmt::format("{} — state: searching (grey), ambiguous (orange), converged (green)", series.topic),
                  .x_label = "sim time [s]", .y_label = "", .width_px = 880, .height_px = 150});
    static const char* kColour[] = {"#999999", "#ff9900", "#2ca02c"};
    static const char* kName[] = {"searching", "ambiguous", "converged"};
    bool named[3] = {false, false, false};
    for (std::size_t k = 0; k + 1 < v.size(); ++k) {
      const int code = std::clamp(static_cast<int>(v[k].second), 0, 2);
      plot.band(v[k].first, v[k + 1].first, kColour[code], 0.8, named[code] ? std::string() : std::string(kName[code]));
      named[code] = true;
    }
    plot.set_range(v.front().first, v.back().first, 0.0, 1.0);
    out += plot.render();
  }
  return out;
}

std::string statistics_plots(const RunTrace& trace) {
  // The fields a person looks at first; others are left to metrics.csv / the recording.
  static const std::vector<std::pair<std::string, std::string>> kFields{
      {"ess", "effective sample size"},           {"spread_xy_m", "particle spread [m]"},
      {"matched_landmarks", "matched landmarks"}, {"particle_count", "particles"},
      {"update_time_s", "time per update [s]"}};
  std::string out;
  for (const auto& series : trace.statistics) {
    for (const auto& [field, label] : kFields) {
      const auto it = series.fields.find(field);
      if (it == series.fields.end() || it->second.empty()) continue;
      std::vector<double> t, v;
      for (const auto& [ts, value] : it->second) t.push_back(ts), v.push_back(value);
      SvgPlot plot({.title = fmt::format("{} — {}", series.topic, label), .x_label = "sim time [s]", .y_label = label,
                    .width_px = 440, .height_px = 220, .y_from_zero = true});
      plot.line(field, t, v, "#1f77b4", 1.2);
      out += plot.render();
    }
  }
  return out;
}

/// The "Component network" section: the drawing and a legend of the kinds in it.
std::string network_section(const BoardGraph& graph) {
  std::string legend;
  std::vector<std::optional<ComponentKind>> seen;
  bool any_disabled = false;
  for (const auto& node : graph.nodes) {
    any_disabled = any_disabled || !node.enabled;
    if (std::find(seen.begin(), seen.end(), node.kind) != seen.end()) continue;
    seen.push_back(node.kind);
    legend += fmt::format("<span class=\"swatch\" style=\"background:{}\"></span>{} ", kind_fill_colour(node.kind),
                          xml_escape(kind_name(node.kind)));
  }
  if (any_disabled)
    legend += fmt::format("<span class=\"swatch\" style=\"background:{}\"></span>disabled ", disabled_fill_colour());
  return "<h2>Component network</h2><div class=\"network\">" + network_svg(graph) + "</div>" +
         "<p class=\"note\">" + legend +
         "— solid edges feed trigger inputs, dashed ones passive inputs (read when the component runs); edge labels "
         "are payload types; grey ports are unconnected. <code>vtb validate SCENARIO --graph FILE.svg</code> draws it alone.</p>";
}

constexpr const char* kStyle = R"(
body{font-family:sans-serif;margin:20px;color:#222;max-width:1200px}
h1{font-size:20px;margin-bottom:4px} h2{font-size:16px;margin-top:28px;border-bottom:1px solid #ddd}
table{border-collapse:collapse;font-size:13px} th,td{padding:3px 10px;border-bottom:1px solid #eee;text-align:left}
table.kv th{color:#555;font-weight:normal} td.num{text-align:right;font-variant-numeric:tabular-nums}
.plots svg{margin:6px 8px 6px 0;border:1px solid #eee} .note{color:#666;font-size:12px}
.network{overflow-x:auto;border:1px solid #eee} .network svg{max-width:none}
.swatch{display:inline-block;width:11px;height:11px;border:1px solid #999;margin:0 3px 0 8px;vertical-align:middle}
)";

}  // namespace

TerrainImage render_terrain(const world::World& world, int max_px) {
  const auto ext = world.extents();
  const double w = ext.width(), h = ext.max_y - ext.min_y;
  const double step = std::max(w, h) / std::max(max_px, 16);
  const int cols = std::max(2, static_cast<int>(std::ceil(w / step)));
  const int rows = std::max(2, static_cast<int>(std::ceil(h / step)));
  cv::Mat image(rows, cols, CV_8UC3);
  const Vec3 light = Vec3(-1.0, 1.0, 1.4).normalized();  // from the north-west, 45 degrees up
  const auto [lo, hi] = world.heightfield().height_range();
  const double range = std::max(static_cast<double>(hi - lo), 1e-6);
  for (int r = 0; r < rows; ++r) {
    const double y = ext.max_y - (r + 0.5) * h / rows;
    for (int c = 0; c < cols; ++c) {
      const double x = ext.min_x + (c + 0.5) * w / cols;
      const double shade = std::clamp(world.normal_at(x, y).dot(light), 0.0, 1.0);
      const double elevation = (world.height_at(x, y) - lo) / range;  // 0..1, tints low ground darker
      const double v = 0.35 + 0.5 * shade + 0.15 * elevation;
      // Sand-coloured relief (B, G, R).
      image.at<cv::Vec3b>(r, c) = cv::Vec3b(cv::saturate_cast<uchar>(170 * v), cv::saturate_cast<uchar>(205 * v),
                                            cv::saturate_cast<uchar>(235 * v));
    }
  }
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", image, png)) throw RuntimeError("encoding the terrain picture as PNG failed");
  return {"data:image/png;base64," + base64_encode(png), ext.min_x, ext.min_y, ext.max_x, ext.max_y};
}

std::optional<std::size_t> estimate_series_index(const std::vector<std::string>& fix_component_types) {
  for (std::size_t k = 0; k < fix_component_types.size(); ++k)
    if (is_localization(fix_component_types[k])) return k;
  if (fix_component_types.empty()) return std::nullopt;
  return 0;
}

const TraceSeries<TraceFix>* estimate_series(const RunTrace& trace) {
  std::vector<std::string> types;
  for (const auto& s : trace.fixes) types.push_back(s.component_type);
  const auto k = estimate_series_index(types);
  return k ? &trace.fixes[*k] : nullptr;
}

std::optional<ErrorRow> error_row(const TraceFix& f, std::span<const TruthPose2> truth) {
  const auto at = interpolate(truth, f.t_s);
  if (!at) return std::nullopt;
  ErrorRow r;
  r.truth = *at;
  r.t_s = f.t_s;
  r.estimate = f;
  const double dx = f.x - r.truth.x_m, dy = f.y - r.truth.y_m;
  r.error_m = std::hypot(dx, dy);
  r.heading_error_rad = f.has_heading ? wrap_angle(f.heading - r.truth.heading_rad) : kNaN;
  r.nees = nees_2d(dx, dy, f.cov_xx, f.cov_xy, f.cov_yy).value_or(kNaN);
  return r;
}

std::vector<ErrorRow> error_rows(const RunTrace& trace) {
  std::vector<ErrorRow> rows;
  const auto* est = estimate_series(trace);
  if (!est) return rows;
  for (const auto& f : est->samples) {
    if (auto r = error_row(f, trace.truth)) rows.push_back(*r);
  }
  return rows;
}

std::string metrics_csv_header() {
  return "t_s,truth_x_m,truth_y_m,truth_heading_rad,estimate_x_m,estimate_y_m,estimate_heading_rad,status,"
         "error_m,heading_error_rad,sigma_x_m,sigma_y_m,nees\n";
}

std::string metrics_csv_line(const ErrorRow& r) {
  const auto num = [](double v) { return std::isfinite(v) ? fmt::format("{}", v) : std::string(); };
  return fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", r.t_s, r.truth.x_m, r.truth.y_m, r.truth.heading_rad,
                     r.estimate.x, r.estimate.y, r.estimate.has_heading ? num(r.estimate.heading) : "", r.estimate.status,
                     r.error_m, num(r.heading_error_rad), num(std::sqrt(std::max(r.estimate.cov_xx, 0.0))),
                     num(std::sqrt(std::max(r.estimate.cov_yy, 0.0))), num(r.nees));
}

void write_metrics_csv(const std::filesystem::path& path, const RunTrace& trace) {
  std::string text = metrics_csv_header();
  for (const auto& r : error_rows(trace)) text += metrics_csv_line(r);
  write_output_file(path, text, "metrics table");
}

std::string render_report(const ReportInputs& in) {
  static const RunTrace kEmpty;
  const RunTrace& trace = in.trace ? *in.trace : kEmpty;
  const json& s = in.summary;
  const auto get = [&](const char* key) { return s.contains(key) ? format_value(s[key]) : std::string("—"); };
  const std::string scenario = s.value("scenario", std::string("(scenario)"));

  std::string html;
  html += "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">";
  html += fmt::format("<title>vtb report — {}</title><style>{}</style></head><body>", xml_escape(scenario), kStyle);
  html += fmt::format("<h1>vtb run report — {}</h1><p>{}</p>", xml_escape(scenario),
                      xml_escape(s.value("description", std::string())));

  // Summary metrics first: that is what a person opens the report for.
  html += "<h2>Summary</h2>";
  if (s.contains("metrics") && s["metrics"].is_object() && !s["metrics"].empty()) {
    html += "<table><tr><th>metric</th><th>value</th></tr>";
    for (const auto& [k, v] : s["metrics"].items())
      if (!v.is_object())
        html += fmt::format("<tr><td>{}</td><td class=\"num\">{}</td></tr>", xml_escape(k), xml_escape(format_value(v)));
    html += "</table>";
  } else {
    html += "<p class=\"note\">No metrics: this scenario has no scoring component.</p>";
  }

  html += "<h2>Trajectory</h2><div class=\"plots\">" + trajectory_plot(in, trace) + "</div>";
  html += fmt::format("<p class=\"note\">Ground truth from {}. Detections are drawn at the true pose of their time.</p>",
                      trace.truth_topic.empty() ? std::string("(none)") : xml_escape(trace.truth_topic));
  const auto rows = error_rows(trace);
  if (!rows.empty()) {
    html += "<h2>Error against time</h2><div class=\"plots\">" + error_plots(trace, rows) + state_timeline(trace) + "</div>";
  }
  const std::string stats = statistics_plots(trace);
  if (!stats.empty()) html += "<h2>Filter statistics</h2><div class=\"plots\">" + stats + "</div>";

  if (!in.stereo.empty()) {
    html += "<h2>Stereo detections</h2><p class=\"note\">The left image with the detections (orange: rocks, their "
            "ellipses; green: trees, bands of their width) beside the disparity (turbo; darker: filled, black: "
            "none).</p>";
    for (const ReportPicture& p : in.stereo) {
      html += fmt::format("<figure><img style=\"max-width:100%\" alt=\"{0}\" src=\"data:image/jpeg;base64,{1}\">"
                          "<figcaption>{0}</figcaption></figure>",
                          xml_escape(p.caption), base64_encode(p.jpeg));
    }
  }

  html += "<h2>Run</h2>";
  std::vector<std::pair<std::string, std::string>> meta{
      {"scenario", scenario},       {"seed", get("seed")},
      {"duration [s]", get("duration_s")}, {"sim time [s]", get("sim_time_s")},
      {"wall time [s]", get("wall_time_s")}, {"real-time factor", get("real_time_factor")},
      {"stopped by", get("stopped_by")}, {"peak RSS [MiB]", get("peak_rss_mib")},
      {"vtb version", get("vtb_version")}, {"git revision", get("git_revision")},
      {"ideal sensors (--ideal)", get("ideal")}, {"replay of", get("replay_of")}};
  if (s.contains("overrides") && s["overrides"].is_array() && !s["overrides"].empty()) {
    std::string o;
    for (const auto& v : s["overrides"]) o += (o.empty() ? "" : "  ") + v.get<std::string>();
    meta.emplace_back("overrides (--set)", o);
  }
  html += table(meta);

  if (in.network) html += network_section(*in.network);
  if (s.contains("components") && s["components"].is_object()) {
    html += "<h2>Components</h2><table><tr><th>name</th><th>type</th><th>state</th><th>ticks</th><th>reactions</th>"
            "<th>published</th><th>dropped</th><th>time [s]</th></tr>";
    for (const auto& [name, c] : s["components"].items()) {
      html += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>"
          "<td class=\"num\">{}</td><td class=\"num\">{}</td></tr>",
          xml_escape(name), xml_escape(c.value("type", std::string())), xml_escape(c.value("state", std::string())),
          format_value(c.value("ticks", json())), format_value(c.value("reactions", json())),
          format_value(c.value("published", json())), format_value(c.value("dropped", json())),
          format_value(c.value("time_s", json())));
    }
    html += "</table>";
  }
  html += "<p class=\"note\">Written by vtb. The time series behind the error plot are in metrics.csv; every sample is "
          "in the recording when the run was recorded.</p></body></html>\n";
  return html;
}

void write_report(const std::filesystem::path& path, const ReportInputs& inputs) {
  write_output_file(path, render_report(inputs), "report");
}

}  // namespace vtb::experiment
