// vtb plot-scan RUN_DIR -o FILE.png [--component NAME] [--time T]: the ideal and the realistic
// laser scan of one instant, drawn together (top view in the sensor frame), from the run's recording.

#include <fmt/format.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "commands.hpp"
#include "modules.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/core/suggest.hpp"
#include "vtb/record/recording.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::app {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

struct PlotOptions {
  std::string run_dir;
  std::string output;
  std::string component;  // a laser, or the error model whose output is the realistic scan ("" = the first laser)
  double time_s = -1.0;   // seconds after the recording's start (< 0: the middle)
};

fs::path recording_of(const fs::path& run_dir) {
  const fs::path summary_path = run_dir / "summary.json";
  if (!fs::exists(summary_path)) throw InputError(fmt::format("{} is not a run directory (no summary.json)", run_dir.string()));
  note_input_file(summary_path);
  std::ifstream in(summary_path);
  json summary;
  try {
    summary = json::parse(in);
  } catch (const json::exception& e) {
    throw InputError(fmt::format("{}: not valid JSON: {}", summary_path.string(), e.what()));
  }
  if (!summary.contains("recording") || !summary["recording"].is_object()) {
    throw InputError(fmt::format("the run in {} made no recording", run_dir.string()),
                     std::nullopt, "record the scans: a `record` section in the scenario, or `vtb run --record FILE`");
  }
  // Paths in a run directory are relative to it (a copied run directory plots its own
  // recording); an absolute path is a recording written outside the run directory. Older
  // summaries named the recording relative to the working directory of the run: the file of that
  // name in the run directory is taken then.
  const fs::path named = summary["recording"]["file"].get<std::string>();
  if (named.is_absolute()) return named;
  const fs::path inside = run_dir / named;
  if (!fs::exists(inside) && fs::exists(run_dir / named.filename())) return run_dir / named.filename();
  return inside;
}

/// The laser scans of one sensor: the recorded LaserScan topics whose samples are in its frame.
/// `ideal` is the scan its producer (a sensor) published; `chain` the error models' outputs, in
/// recording (= board) order.
struct SensorScans {
  std::string frame;
  std::string ideal;
  std::vector<std::string> chain;
};

/// The recording's scans grouped by sensor (by the frame of each topic's first sample), sensors in
/// recording order. A recording without producer kinds (an older vtb) counts each sensor's first
/// scan as the ideal one.
std::vector<SensorScans> scans_by_sensor(record::RecordingReader& reader) {
  std::vector<SensorScans> sensors;
  for (const record::RecordedTopic& t : reader.topics()) {
    if (t.type != &payload_type<LaserScan>() || t.message_count == 0) continue;
    auto cursor = reader.samples({t.topic});
    const auto first = cursor.next();
    if (!first) continue;
    const std::string frame(first->sample.frame.name());
    auto it = std::find_if(sensors.begin(), sensors.end(), [&](const auto& s) { return s.frame == frame; });
    if (it == sensors.end()) it = sensors.insert(sensors.end(), SensorScans{frame, {}, {}});
    const bool error_output = t.info.producer_kind ? *t.info.producer_kind == ComponentKind::kErrorModel : !it->ideal.empty();
    if (!error_output && it->ideal.empty()) it->ideal = t.topic;
    else it->chain.push_back(t.topic);
  }
  return sensors;
}

/// The realistic end of a sensor's error chain: the last error-model output that feeds no other
/// recorded error model of the sensor (vtb.source), else the last one recorded.
std::string chain_end(const record::RecordingReader& reader, const SensorScans& sensor) {
  auto feeds_another = [&](const std::string& topic) {
    return std::any_of(sensor.chain.begin(), sensor.chain.end(),
                       [&](const auto& other) { return reader.topics()[*reader.find_topic(other)].info.source == topic; });
  };
  for (auto it = sensor.chain.rbegin(); it != sensor.chain.rend(); ++it) {
    if (!feeds_another(*it)) return *it;
  }
  return sensor.chain.empty() ? sensor.ideal : sensor.chain.back();
}

/// The component that publishes a recorded topic ("component.port").
std::string component_of(const std::string& topic) { return topic.substr(0, topic.find('.')); }

struct ScanChoice {
  std::string ideal;  // "" = not recorded
  std::string real;
  std::vector<std::string> other_sensors;
};

/// The scans to draw: of the sensor (or error model) named by `component`, else of the first sensor.
ScanChoice choose_scans(record::RecordingReader& reader, const std::string& component, const fs::path& file) {
  const std::vector<SensorScans> sensors = scans_by_sensor(reader);
  if (sensors.empty()) throw InputError(fmt::format("{} holds no laser scans", file.string()));
  const SensorScans* chosen = &sensors.front();
  std::string real;
  if (!component.empty()) {
    chosen = nullptr;
    std::vector<std::string> names;
    for (const auto& s : sensors) {
      for (const auto& t : s.chain) {
        names.push_back(component_of(t));
        if (component_of(t) == component) {
          chosen = &s;
          real = t;
        }
      }
      if (!s.ideal.empty()) names.push_back(component_of(s.ideal));
      if (!chosen && (s.frame == component || (!s.ideal.empty() && component_of(s.ideal) == component))) chosen = &s;
    }
    if (chosen == nullptr) {
      throw InputError(fmt::format("{}: no recorded scan of a sensor or error model '{}'", file.string(), component),
                       std::nullopt, suggestion_for(component, names));
    }
  }
  ScanChoice choice;
  choice.ideal = chosen->ideal;
  choice.real = real.empty() ? chain_end(reader, *chosen) : real;
  if (choice.real.empty()) choice.real = chosen->ideal;
  if (choice.real == choice.ideal) choice.ideal.clear();  // no error model recorded: draw the scan alone
  for (const auto& s : sensors) {
    if (&s != chosen) choice.other_sensors.push_back(s.frame);
  }
  return choice;
}

std::optional<Sample<LaserScan>> scan_near(record::RecordingReader& reader, const std::string& topic, TimeNs t) {
  std::optional<Sample<LaserScan>> best;
  TimeNs best_dt = kTimeMax;
  auto cursor = reader.samples({topic});
  while (auto s = cursor.next()) {
    const TimeNs dt = std::abs(s->sample.stamp - t);
    if (dt < best_dt) {
      best_dt = dt;
      best = Sample<LaserScan>{s->sample.stamp, s->sample.frame, std::static_pointer_cast<const LaserScan>(s->sample.payload)};
    }
    if (s->sample.stamp > t && best_dt < dt) break;
  }
  return best;
}

void plot(const PlotOptions& o) {
  const fs::path file = recording_of(o.run_dir);
  check_output_file(o.output, "picture");
  const Registry registry = full_registry();
  record::RecordingReader reader(file, registry);
  const ScanChoice choice = choose_scans(reader, o.component, file);
  const std::string& ideal = choice.ideal;
  const std::string& real = choice.real;
  const TimeNs t = o.time_s >= 0.0 ? reader.start_time() + seconds_to_ns(o.time_s)
                                   : reader.start_time() + (reader.end_time() - reader.start_time()) / 2;
  const auto real_scan = scan_near(reader, real, t);
  if (!real_scan) throw InputError(fmt::format("no scan on {} in {}", real, file.string()));
  std::optional<Sample<LaserScan>> ideal_scan;
  if (!ideal.empty() && ideal != real) ideal_scan = scan_near(reader, ideal, real_scan->stamp);

  // Drawing: sensor frame x (forward) up, y (left) to the left; metres to pixels.
  constexpr int kSize = 900;
  constexpr int kMargin = 40;
  double extent = 1.0;
  const std::array<const Sample<LaserScan>*, 2> scans{&*real_scan, ideal_scan ? &*ideal_scan : nullptr};
  for (const Sample<LaserScan>* s : scans) {
    if (s == nullptr) continue;
    for (std::size_t i = 0; i < s->value().size(); ++i) {
      if (s->value().has_return(i)) extent = std::max(extent, s->value().point(i).head<2>().norm());
    }
  }
  extent = std::ceil(extent * 1.05);
  const double scale = (kSize / 2.0 - kMargin) / extent;
  const cv::Point centre(kSize / 2, kSize / 2);
  auto px = [&](const Vec3& p) { return cv::Point(centre.x - static_cast<int>(p.y() * scale), centre.y - static_cast<int>(p.x() * scale)); };
  cv::Mat image(kSize, kSize, CV_8UC3, cv::Scalar(255, 255, 255));
  for (double r = extent / 4; r <= extent + 1e-9; r += extent / 4) {
    cv::circle(image, centre, static_cast<int>(r * scale), cv::Scalar(225, 225, 225), 1, cv::LINE_AA);
    cv::putText(image, fmt::format("{:.0f} m", r), cv::Point(centre.x + 4, centre.y - static_cast<int>(r * scale) - 4),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(150, 150, 150), 1, cv::LINE_AA);
  }
  const cv::Scalar kIdeal(200, 120, 30);   // blue (BGR)
  const cv::Scalar kReal(30, 30, 220);     // red
  const cv::Scalar kLost(170, 170, 170);
  std::size_t ideal_returns = 0;
  std::size_t real_returns = 0;
  std::size_t lost = 0;
  if (ideal_scan) {
    const LaserScan& s = ideal_scan->value();
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (!s.has_return(i)) continue;
      ++ideal_returns;
      cv::line(image, centre, px(s.point(i)), cv::Scalar(245, 232, 215), 1, cv::LINE_AA);
    }
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s.has_return(i)) cv::circle(image, px(s.point(i)), 3, kIdeal, 1, cv::LINE_AA);
    }
  }
  const LaserScan& r = real_scan->value();
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (r.has_return(i)) {
      ++real_returns;
      cv::circle(image, px(r.point(i)), 2, kReal, cv::FILLED, cv::LINE_AA);
    } else if (ideal_scan && i < ideal_scan->value().size() && ideal_scan->value().has_return(i)) {
      ++lost;
      cv::drawMarker(image, px(ideal_scan->value().point(i)), kLost, cv::MARKER_TILTED_CROSS, 7, 1, cv::LINE_AA);
    }
  }
  cv::circle(image, centre, 5, cv::Scalar(0, 0, 0), cv::FILLED);
  cv::arrowedLine(image, centre, cv::Point(centre.x, centre.y - 30), cv::Scalar(0, 0, 0), 2, cv::LINE_AA, 0, 0.3);
  const double t_s = ns_to_seconds(real_scan->stamp - reader.start_time());
  cv::putText(image, fmt::format("t = {:.2f} s   {}", t_s, file.filename().string()), cv::Point(12, 22),
              cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  int y = kSize - 54;
  if (ideal_scan) {
    cv::circle(image, cv::Point(20, y - 4), 4, kIdeal, 1, cv::LINE_AA);
    cv::putText(image, fmt::format("ideal: {} ({} returns)", ideal, ideal_returns), cv::Point(32, y),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    y += 20;
  }
  cv::circle(image, cv::Point(20, y - 4), 3, kReal, cv::FILLED, cv::LINE_AA);
  cv::putText(image, fmt::format("with error models: {} ({} returns, {} lost)", real, real_returns, lost),
              cv::Point(32, y), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", image, png)) throw RuntimeError("encoding the picture as PNG failed");
  write_output_file(o.output, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()), "picture");
  std::string others;
  for (const auto& s : choice.other_sensors) others += (others.empty() ? "" : ", ") + s;
  fmt::print("{}: {} (ideal) vs {} (realistic) at t = {:.2f} s ({} / {} returns, {} lost){}\n", o.output,
             ideal.empty() ? "-" : ideal, real, t_s, ideal_returns, real_returns, lost,
             others.empty() ? std::string() : fmt::format("; other lasers: {} (--component)", others));
}

}  // namespace

void add_plot_scan_command(CLI::App& app) {
  auto o = std::make_shared<PlotOptions>();
  CLI::App* cmd = app.add_subcommand("plot-scan", "draw the ideal and the realistic laser scan of one instant as a PNG");
  cmd->add_option("RUN_DIR", o->run_dir, "a run's output directory (its recording holds the scans)")->required();
  cmd->add_option("-o,--output", o->output, "the PNG to write")->required();
  cmd->add_option("--component", o->component,
                  "a laser (its scans and the end of its error chain) or an error model (its output is the realistic "
                  "scan); default: the first laser");
  cmd->add_option("--time", o->time_s, "seconds after the recording's start (default: the middle)");
  cmd->callback([o] { plot(*o); });
}

}  // namespace vtb::app
