#pragma once
// The run report: DIR/report.html (one self-contained file — inline SVG and CSS, no scripts, no
// network — that shows what happened at a glance) and DIR/metrics.csv (the estimate-vs-truth
// time series behind it).
//
// report.html: run metadata; the summary metrics; the trajectory over the terrain and the map
// (ground truth, Visual GPS estimate, GPS fixes, odometry dead reckoning, map landmarks by class,
// detections placed with the true pose); position and heading error against time with the
// periods without a converged estimate shaded; filter statistics; the component network as it
// ran (network_svg); per-component counters.

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vtb/board/graph.hpp"
#include "vtb/experiment/run_trace.hpp"

namespace vtb::world {
class World;
}

namespace vtb::experiment {

/// A landmark of the global map (or the world's truth catalogue) for drawing.
struct ReportLandmark {
  double x = 0.0, y = 0.0;
  double diameter = 0.0;
  std::string landmark_class;
};

/// A hill-shaded picture of the terrain as a PNG data: URI, with the rectangle it covers.
struct TerrainImage {
  std::string data_uri;
  double min_x = 0.0, min_y = 0.0, max_x = 0.0, max_y = 0.0;
};

/// Renders a hill-shaded terrain picture at most `max_px` pixels wide/high.
[[nodiscard]] TerrainImage render_terrain(const world::World& world, int max_px = 700);

/// A picture for the report: a caption and the JPEG's bytes.
struct ReportPicture {
  std::string caption;
  std::vector<std::uint8_t> jpeg;
};

struct ReportInputs {
  nlohmann::json summary;  ///< what summary.json holds
  const RunTrace* trace = nullptr;
  std::vector<ReportLandmark> map;  ///< drawn by class; may be empty
  std::string map_source;           ///< "global map", "world truth catalogue", ...
  std::optional<TerrainImage> terrain;
  std::optional<BoardGraph> network;  ///< the run's board (vtb::board_graph); drawn when present
  std::vector<ReportPicture> stereo;  ///< the stereo detectors' snapshots (trace.snapshots), in order
};

/// One row per estimate sample (the Visual GPS fix series, else the first fix series) that has
/// truth at its time: t, truth, estimate, errors, status, reported sigma, NEES.
struct ErrorRow {
  double t_s = 0.0;
  TruthPose2 truth;  ///< interpolated to t_s (experiment::interpolate, as the metrics do)
  TraceFix estimate;
  double error_m = 0.0;
  double heading_error_rad = 0.0;  ///< NaN without an estimated heading
  double nees = 0.0;               ///< 2D position NEES; NaN without a positive covariance
};
/// The estimate series used for errors: the first fix output of a localization.* component,
/// else the first fix output; nullptr without fixes.
[[nodiscard]] const TraceSeries<TraceFix>* estimate_series(const RunTrace& trace);
/// The index in `fix_component_types` (of a trace's fix series, in order) that estimate_series picks.
[[nodiscard]] std::optional<std::size_t> estimate_series_index(const std::vector<std::string>& fix_component_types);
[[nodiscard]] std::vector<ErrorRow> error_rows(const RunTrace& trace);
/// The row of one estimate against `truth` (sorted by time; interpolated as the metrics do), or
/// nothing when the truth does not cover its time.
[[nodiscard]] std::optional<ErrorRow> error_row(const TraceFix& estimate, std::span<const TruthPose2> truth);

/// metrics.csv: its header line and one line per ErrorRow (both with the newline).
[[nodiscard]] std::string metrics_csv_header();
[[nodiscard]] std::string metrics_csv_line(const ErrorRow& row);
/// Writes metrics.csv (header + one line per ErrorRow). Throws RuntimeError on I/O failure.
void write_metrics_csv(const std::filesystem::path& path, const RunTrace& trace);
/// The HTML text of the report.
[[nodiscard]] std::string render_report(const ReportInputs& inputs);
/// Writes report.html atomically (temp file + rename). Throws RuntimeError on I/O failure.
void write_report(const std::filesystem::path& path, const ReportInputs& inputs);

}  // namespace vtb::experiment
