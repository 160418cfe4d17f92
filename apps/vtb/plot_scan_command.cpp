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
#include "vtb/board/scenario.hpp"
#include "vtb/core/error.hpp"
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
  std::string component;  // the error model whose output is the realistic scan ("" = the chain's end)
  double time_s = -1.0;   // seconds after the recording's start (< 0: the middle)
};

fs::path recording_of(const fs::path& run_dir) {
  const fs::path summary_path = run_dir / "summary.json";
  if (!fs::exists(summary_path)) throw InputError(fmt::format("{} is not a run directory (no summary.json)", run_dir.string()));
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
  fs::path file = summary["recording"]["file"].get<std::string>();
  if (!fs::exists(file) && fs::exists(run_dir / file.filename())) file = run_dir / file.filename();
  return file;
}

/// The LaserScan topic feeding `component` through the scenario's connections, back to a sim.* source.
std::string ideal_topic_for(const Scenario& scenario, std::string consumer) {
  for (int guard = 0; guard < 64; ++guard) {
    const ConnectionSpec* feed = nullptr;
    for (const auto& c : scenario.connections) {
      if (c.consumer == consumer) feed = &c;
    }
    if (feed == nullptr) return {};
    const ComponentSpec* producer = scenario.find_component(feed->producer);
    if (producer != nullptr && producer->type.rfind("sim.", 0) == 0) return feed->producer + "." + feed->output;
    consumer = feed->producer;
  }
  return {};
}

/// The last component of the chain that starts at `topic` (following single LaserScan consumers).
std::string chain_end(const Scenario& scenario, const std::vector<std::string>& recorded, std::string topic) {
  std::string best = topic;
  for (int guard = 0; guard < 64; ++guard) {
    const ConnectionSpec* next = nullptr;
    for (const auto& c : scenario.connections) {
      if (c.producer + "." + c.output == topic) next = &c;
    }
    if (next == nullptr) break;
    const ComponentSpec* consumer = scenario.find_component(next->consumer);
    if (consumer == nullptr || consumer->type.rfind("error.", 0) != 0) break;
    topic = next->consumer + ".out";
    if (std::find(recorded.begin(), recorded.end(), topic) != recorded.end()) best = topic;
  }
  return best;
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
  const Registry registry = full_registry();
  record::RecordingReader reader(file, registry);
  std::vector<std::string> scan_topics;
  for (const auto& t : reader.topics()) {
    if (t.type == &payload_type<LaserScan>()) scan_topics.push_back(t.topic);
  }
  if (scan_topics.empty()) throw InputError(fmt::format("{} holds no laser scans", file.string()));
  const auto scenario_meta = reader.metadata("vtb.scenario");
  const Scenario scenario = parse_scenario(scenario_meta.count("text") ? scenario_meta.at("text") : "duration: 1\ncomponents: []\n",
                                           scenario_meta.count("path") ? scenario_meta.at("path") : file.string());
  std::string ideal;
  std::string real;
  if (!o.component.empty()) {
    for (const auto& t : scan_topics) {
      if (t.rfind(o.component + ".", 0) == 0) real = t;
    }
    if (real.empty()) {
      std::vector<std::string> names;
      for (const auto& t : scan_topics) names.push_back(t.substr(0, t.find('.')));
      throw InputError(fmt::format("no recorded scan of component '{}'", o.component), std::nullopt,
                       suggestion_for(o.component, names));
    }
    ideal = ideal_topic_for(scenario, o.component);
  } else {
    for (const auto& t : scan_topics) {
      const ComponentSpec* c = scenario.find_component(t.substr(0, t.find('.')));
      if (c != nullptr && c->type.rfind("sim.", 0) == 0 && ideal.empty()) ideal = t;
    }
    if (ideal.empty()) ideal = scan_topics.front();
    real = chain_end(scenario, scan_topics, ideal);
  }
  if (std::find(scan_topics.begin(), scan_topics.end(), ideal) == scan_topics.end()) ideal.clear();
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
  if (!cv::imwrite(o.output, image)) throw RuntimeError(fmt::format("cannot write {}", o.output));
  fmt::print("{}: {} vs {} at t = {:.2f} s ({} / {} returns, {} lost)\n", o.output, ideal.empty() ? "-" : ideal, real, t_s,
             ideal_returns, real_returns, lost);
}

}  // namespace

void add_plot_scan_command(CLI::App& app) {
  auto o = std::make_shared<PlotOptions>();
  CLI::App* cmd = app.add_subcommand("plot-scan", "draw the ideal and the realistic laser scan of one instant as a PNG");
  cmd->add_option("RUN_DIR", o->run_dir, "a run's output directory (its recording holds the scans)")->required();
  cmd->add_option("-o,--output", o->output, "the PNG to write")->required();
  cmd->add_option("--component", o->component, "the error model whose output is the realistic scan (default: the chain's end)");
  cmd->add_option("--time", o->time_s, "seconds after the recording's start (default: the middle)");
  cmd->callback([o] { plot(*o); });
}

}  // namespace vtb::app
