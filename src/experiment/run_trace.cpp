#include "vtb/experiment/run_trace.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string_view>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "vtb/board/board.hpp"
#include "vtb/board/types.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/excerpt.hpp"
#include "vtb/core/geometry.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/experiment/metrics.hpp"
#include "vtb/experiment/report.hpp"
#include "vtb/perception/stereo_detector.hpp"
#include "vtb/perception/stereo_matcher.hpp"
#include "vtb/sensors/image_mat.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/types.hpp"

// trace.tsv, one record per line, fields separated by tabs, numbers in the shortest text that
// reads back to the same double ("nan" and "inf" allowed):
//   vtb-trace 1 START_S                       first line
//   truth TOPIC                               the truth series (at most one)
//   series KIND K TOPIC COMPONENT_TYPE        KIND fix | odometry | detections | statistics
//   T t x y heading                           a truth sample
//   F K t x y has_heading heading cov_xx cov_xy cov_yy status
//   O K t x y heading
//   D K t x_robot y_robot diameter class
//   S K t field value
//   P component t file                        a stereo detector's snapshot (a JPEG beside the trace)

namespace vtb::experiment {
namespace {

namespace fs = std::filesystem;

double yaw_of(const std::array<double, 4>& q) {  // (w, x, y, z)
  return std::atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
}

/// True when a sample at t should be kept after one at `last` (thinning).
bool due(double t, double& last, double interval) {
  if (t < last + interval) return false;
  last = t;
  return true;
}

/// A name written into one tab-separated field: no tabs or line breaks.
std::string field_text(std::string_view name) {
  std::string out(name);
  for (char& c : out)
    if (c == '\t' || c == '\n' || c == '\r') c = '_';
  return out;
}

/// The latest sample of the output feeding `input` of `c`, if it has the stamp `stamp`.
std::optional<AnySample> input_sample(const Component& c, std::string_view input, TimeNs stamp) {
  const InputBase* in = c.find_input(input);
  if (in == nullptr || in->source() == nullptr) return std::nullopt;
  auto s = in->source()->latest_any();
  if (!s || s->stamp != stamp) return std::nullopt;
  return s;
}

/// A stereo detector's snapshot: the left image (the one its disparity came from, as it came in:
/// for a distorted pair the outlines, in rectified pixels, are off by the distortion) with the
/// detections drawn, beside the colour-mapped disparity; JPEG bytes, empty when the images are
/// not there.
std::vector<std::uint8_t> stereo_snapshot_of(const Board& board, const Component& detector, const AnySample& found) {
  const auto disparity = input_sample(detector, "disparity", found.stamp);
  if (!disparity) return {};
  const Component* stage = nullptr;
  for (const Component* c : board.order()) {
    for (const auto& out : c->outputs()) {
      if (out.get() == detector.find_input("disparity")->source()) stage = c;
    }
  }
  const auto left = stage != nullptr ? input_sample(*stage, "left", found.stamp) : std::nullopt;
  const auto valid = input_sample(detector, "valid", found.stamp);
  if (!left) return {};
  const Image& d = *static_cast<const Image*>(disparity->payload.get());
  const Image& l = *static_cast<const Image*>(left->payload.get());
  if (d.encoding != "32FC1" || (l.encoding != "mono8" && l.encoding != "rgb8") || d.width != l.width ||
      d.height != l.height) {
    return {};
  }
  const cv::Mat dm = image_view(d, "32FC1");
  const cv::Mat vm = valid ? image_view(*static_cast<const Image*>(valid->payload.get()), "mono8")
                           : cv::Mat(dm.size(), CV_8U, cv::Scalar(255));
  cv::Mat canvas;
  cv::cvtColor(image_view(l), canvas, l.encoding == "mono8" ? cv::COLOR_GRAY2BGR : cv::COLOR_RGB2BGR);
  const auto& landmarks = static_cast<const LandmarkObservations*>(found.payload.get())->landmarks;
  const auto& outlines = dynamic_cast<const perception::StereoLandmarkDetector&>(detector).last_outlines();
  const Isometry3 T_base_optical = board.frames().lookup(kBaseLinkFrame, optical_frame(disparity->frame.name()));
  perception::draw_stereo_detections(canvas, landmarks, outlines, perception::StereoGeometry{d.fx_px, d.cx_px, d.cy_px, 0.0},
                                     T_base_optical);
  cv::Mat both;
  cv::hconcat(canvas, perception::disparity_view(dm, vm, 1e4), both);
  std::vector<std::uint8_t> jpeg;
  cv::imencode(".jpg", both, jpeg, {cv::IMWRITE_JPEG_QUALITY, 85});
  return jpeg;
}

/// The snapshot, or nothing when it cannot be made (a frame the tree does not have, an OpenCV
/// error): a picture for people never stops a run.
std::vector<std::uint8_t> stereo_snapshot(const Board& board, const Component& detector, const AnySample& found) {
  try {
    return stereo_snapshot_of(board, detector, found);
  } catch (const std::exception&) {
    return {};
  }
}

/// A file written as the run goes, under its temporary name until commit, flushed now and then
/// so that a killed run leaves what it had.
class StreamFile {
 public:
  StreamFile(const fs::path& path, std::string_view what) : output_(path, what), what_(what) {
    file_ = std::fopen(output_.temp_path().c_str(), "wb");
    if (file_ == nullptr) throw RuntimeError(fmt::format("cannot write the {} {}", what_, output_.temp_path().string()));
  }
  StreamFile(const StreamFile&) = delete;
  StreamFile& operator=(const StreamFile&) = delete;
  ~StreamFile() {
    if (file_ != nullptr) std::fclose(file_);
  }

  void write(std::string_view text) {
    if (failed_) return;
    if (std::fwrite(text.data(), 1, text.size(), file_) != text.size()) failed_ = true;
    ++lines_;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_flush_ > std::chrono::milliseconds(500)) {
      std::fflush(file_);
      last_flush_ = now;
    }
  }
  [[nodiscard]] std::size_t lines() const { return lines_; }

  void commit() {
    const bool closed = std::fclose(file_) == 0;
    file_ = nullptr;
    if (failed_ || !closed) {
      throw RuntimeError(fmt::format("writing the {} {} failed (disk full?)", what_, output_.temp_path().string()));
    }
    output_.commit();
  }
  /// Keeps the file under its temporary name if it holds more than `header_lines` lines.
  std::optional<fs::path> abandon(std::size_t header_lines) {
    if (file_ != nullptr) std::fclose(file_);
    file_ = nullptr;
    if (lines_ <= header_lines) return std::nullopt;  // the OutputFile removes it
    return output_.keep_partial();
  }
  [[nodiscard]] const fs::path& temp_path() const { return output_.temp_path(); }

 private:
  OutputFile output_;
  std::string what_;
  std::FILE* file_ = nullptr;
  bool failed_ = false;
  std::size_t lines_ = 0;
  std::chrono::steady_clock::time_point last_flush_ = std::chrono::steady_clock::now();
};

}  // namespace

struct TraceCollector::State {
  static constexpr double kTruthKept_s = 60.0;
  StreamFile trace;
  StreamFile metrics;
  std::size_t trace_header_lines = 0;
  std::optional<std::size_t> estimate_series;  // index of the fix series whose rows go to metrics.csv
  // Estimates waiting for truth at a later time, in arrival order, and the truth they may need.
  std::deque<TraceFix> pending;
  std::vector<TruthPose2> truth;  // from truth_head on: the kept window (contiguous for interpolate)
  std::size_t truth_head = 0;
  bool finished = false;

  State(const fs::path& out_dir)
      : trace(out_dir / kTraceFile, "run trace"), metrics(out_dir / kMetricsFile, "metrics table") {}

  void add_truth(const TruthPose2& p) {
    truth.push_back(p);
    emit_ready(false);
  }
  void add_estimate(const TraceFix& f) {
    pending.push_back(f);
    emit_ready(false);
  }

  /// Writes the rows of the pending estimates that the truth now covers, oldest first; an estimate
  /// is ready once a truth sample later than it exists (then its bracket is final: the row is the
  /// one error_rows() computes on the whole series), or at the end.
  void emit_ready(bool at_end) {
    while (!pending.empty()) {
      const TraceFix& f = pending.front();
      if (!at_end && !(!truth.empty() && truth.back().t_s > f.t_s)) break;  // its truth may come
      if (auto row = error_row(f, std::span<const TruthPose2>(truth).subspan(truth_head))) {
        metrics.write(metrics_csv_line(*row));
      }
      pending.pop_front();
    }
    // Estimates wait for truth at most kTruthKept_s of estimate time (no truth yet, or the truth
    // has stopped): one that truth more than that late would cover gets no row, so a run without
    // truth does not pile estimates up.
    while (!pending.empty() && pending.front().t_s < pending.back().t_s - kTruthKept_s) pending.pop_front();
    // Keep the truth that the waiting estimates and later ones can still need: from the last
    // sample at or before the oldest waiting estimate, and at least the last kTruthKept_s (an
    // estimate is stamped with its measurement time, which may lie before truth that has already
    // come). An estimate older than that finds no truth and gets no row (as one before the truth).
    if (truth.empty()) return;
    double keep_from = truth.back().t_s - kTruthKept_s;
    if (!pending.empty()) keep_from = std::min(keep_from, pending.front().t_s);
    while (truth.size() - truth_head > 1 && truth[truth_head + 1].t_s <= keep_from) ++truth_head;
    if (truth_head > 1024 && truth_head > truth.size() / 2) {
      truth.erase(truth.begin(), truth.begin() + static_cast<std::ptrdiff_t>(truth_head));
      truth_head = 0;
    }
  }
};

TraceCollector::TraceCollector(Board& board, TimeNs start_time, const fs::path& out_dir, TraceOptions options)
    : state_(std::make_shared<State>(out_dir)) {
  State* st = state_.get();
  st->trace.write(fmt::format("vtb-trace\t1\t{}\n", ns_to_seconds(start_time)));
  st->metrics.write(metrics_csv_header());
  const double interval = options.min_interval_s;
  std::weak_ptr<State> weak = state_;

  // Truth: the first true pose (rover.truth, or a replayed recording's truth topic).
  OutputBase* truth = nullptr;
  for (Component* c : board.order())
    for (const auto& out : c->outputs())
      if (out->type().cpp_type == typeid(Pose3DWithCovariance) && !truth && out->role() == OutputRole::kGroundTruth)
        truth = out.get();
  if (truth) {
    st->trace.write(fmt::format("truth\t{}\n", field_text(truth->topic())));
    auto last = std::make_shared<double>(-1e300);
    truth->add_tap([weak, last, interval](const OutputBase&, const AnySample& s) {
      const auto state = weak.lock();
      const double t = ns_to_seconds(s.stamp);
      if (!state || state->finished || !due(t, *last, interval)) return;
      const auto& p = *static_cast<const Pose3DWithCovariance*>(s.payload.get());
      const TruthPose2 pose{t, p.position[0], p.position[1], yaw_of(p.orientation)};
      state->trace.write(fmt::format("T\t{}\t{}\t{}\t{}\n", pose.t_s, pose.x_m, pose.y_m, pose.heading_rad));
      state->add_truth(pose);
    });
  }

  std::vector<std::string> fix_types;
  std::size_t odometry_series = 0, detection_series = 0, statistics_series = 0;
  for (Component* c : board.order()) {
    for (const auto& out : c->outputs()) {
      const auto& type = out->type();
      auto last = std::make_shared<double>(-1e300);
      if (type.cpp_type == typeid(GpsFix)) fix_types.push_back(c->type());
      const auto declare = [&](const char* kind, std::size_t k) {
        st->trace.write(fmt::format("series\t{}\t{}\t{}\t{}\n", kind, k, field_text(out->topic()), field_text(c->type())));
      };
      if (type.cpp_type == typeid(GpsFix)) {
        const std::size_t k = fix_types.size() - 1;
        declare("fix", k);
        out->add_tap([weak, k, last, interval](const OutputBase&, const AnySample& s) {
          const auto state = weak.lock();
          const double t = ns_to_seconds(s.stamp);
          if (!state || state->finished || !due(t, *last, interval)) return;
          const auto& g = *static_cast<const GpsFix*>(s.payload.get());
          const TraceFix f{t, g.position[0], g.position[1], g.has_heading, g.heading_rad,
                           g.covariance[0], g.covariance[1], g.covariance[4], static_cast<int>(g.status)};
          state->trace.write(fmt::format("F\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\n", k, f.t_s, f.x, f.y,
                                         f.has_heading ? 1 : 0, f.heading, f.cov_xx, f.cov_xy, f.cov_yy, f.status));
          if (state->estimate_series == k) state->add_estimate(f);
        });
      } else if (type.cpp_type == typeid(Odometry)) {
        const std::size_t k = odometry_series++;
        declare("odometry", k);
        out->add_tap([weak, k, last, interval](const OutputBase&, const AnySample& s) {
          const auto state = weak.lock();
          const double t = ns_to_seconds(s.stamp);
          if (!state || state->finished || !due(t, *last, interval)) return;
          const auto& o = *static_cast<const Odometry*>(s.payload.get());
          state->trace.write(fmt::format("O\t{}\t{}\t{}\t{}\t{}\n", k, t, o.pose.x, o.pose.y, o.pose.theta));
        });
      } else if (type.cpp_type == typeid(LandmarkObservations)) {
        const std::size_t k = detection_series++;
        declare("detections", k);
        const double every = options.detection_interval_s;
        const std::size_t max_detections = options.max_detections;
        auto written = std::make_shared<std::size_t>(0);
        out->add_tap([weak, k, last, every, max_detections, written](const OutputBase&, const AnySample& s) {
          const auto state = weak.lock();
          const double t = ns_to_seconds(s.stamp);
          if (!state || state->finished || !due(t, *last, every)) return;
          for (const auto& l : static_cast<const LandmarkObservations*>(s.payload.get())->landmarks) {
            if (*written >= max_detections) return;
            if (!std::isfinite(l.x_m) || !std::isfinite(l.y_m)) continue;
            ++*written;
            state->trace.write(fmt::format("D\t{}\t{}\t{}\t{}\t{}\t{}\n", k, t, l.x_m, l.y_m, l.diameter_m,
                                           field_text(l.landmark_class)));
          }
        });
      } else if (type.name == "vtb.FilterStatistics") {
        const std::size_t k = statistics_series++;
        declare("statistics", k);
        out->add_tap([weak, k, last, interval](const OutputBase&, const AnySample& s) {
          const auto state = weak.lock();
          const double t = ns_to_seconds(s.stamp);
          if (!state || state->finished || !due(t, *last, interval)) return;
          const nlohmann::json j = s.to_json();
          for (const auto& [key, value] : j.items())
            if (value.is_number()) state->trace.write(fmt::format("S\t{}\t{}\t{}\t{}\n", k, t, field_text(key), value.get<double>()));
          // The evidence's verdict as a number (0 searching, 1 ambiguous, 2 converged), for the
          // report's state timeline.
          if (const auto it = j.find("state"); it != j.end() && it->is_string()) {
            const std::string& v = it->get_ref<const std::string&>();
            const int code = v == "converged" ? 2 : v == "ambiguous" ? 1 : v == "searching" ? 0 : -1;
            if (code >= 0) state->trace.write(fmt::format("S\t{}\t{}\tstate\t{}\n", k, t, code));
          }
        });
      }
    }
  }
  // Snapshots of the stereo detectors' work, written beside the trace as they are taken.
  for (Component* c : board.order()) {
    if (dynamic_cast<const perception::StereoLandmarkDetector*>(c) == nullptr) continue;
    OutputBase* out = c->find_output("landmarks");
    if (out == nullptr || options.max_snapshots == 0) continue;
    auto taken = std::make_shared<std::size_t>(0);
    auto next = std::make_shared<double>(-1e300);
    const fs::path dir = out_dir;
    const Board* b = &board;
    const Component* detector = c;
    const std::size_t max = options.max_snapshots;
    const double every = options.snapshot_interval_s;
    out->add_tap([weak, taken, next, dir, b, detector, max, every](const OutputBase&, const AnySample& s) {
      const auto state = weak.lock();
      const double t = ns_to_seconds(s.stamp);
      if (!state || state->finished || *taken >= max || t < *next) return;
      const std::vector<std::uint8_t> jpeg = stereo_snapshot(*b, *detector, s);
      if (jpeg.empty()) return;
      const std::string name = fmt::format("snapshot-{}-{}.jpg", field_text(detector->name()), *taken);
      std::ofstream file(dir / name, std::ios::binary);
      file.write(reinterpret_cast<const char*>(jpeg.data()), static_cast<std::streamsize>(jpeg.size()));
      if (!file) return;  // a snapshot is for people: without it, the report only lacks the picture
      ++*taken;
      *next = t + every;
      state->trace.write(fmt::format("P\t{}\t{}\t{}\n", field_text(detector->name()), t, name));
    });
  }
  st->estimate_series = estimate_series_index(fix_types);
  st->trace_header_lines = st->trace.lines();
}

TraceCollector::~TraceCollector() { (void)abandon(); }

void TraceCollector::finish() {
  State& st = *state_;
  if (st.finished) return;
  st.emit_ready(true);
  st.finished = true;
  st.trace.commit();
  st.metrics.commit();
}

std::vector<TraceCollector::KeptFile> TraceCollector::abandon() {
  State& st = *state_;
  std::vector<KeptFile> kept;
  if (st.finished) return kept;
  st.finished = true;
  if (auto f = st.trace.abandon(st.trace_header_lines)) kept.push_back({"trace", *f});
  if (auto f = st.metrics.abandon(1)) kept.push_back({"metrics table", *f});
  return kept;
}

namespace {

/// The tab-separated fields of a line.
std::vector<std::string_view> split_tabs(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t b = 0;
  while (true) {
    const std::size_t e = line.find('\t', b);
    out.push_back(line.substr(b, e == std::string_view::npos ? std::string_view::npos : e - b));
    if (e == std::string_view::npos) return out;
    b = e + 1;
  }
}

struct TraceParser {
  const fs::path& file;
  std::size_t line_no = 0;

  [[noreturn]] void fail(const std::string& message) const {
    throw InputError(message, SourceLocation{file.string(), static_cast<int>(line_no), 0},
                     "a trace.tsv is written by `vtb run`; this one is damaged or not one");
  }
  double number(std::string_view text) const {
    double v = 0.0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec != std::errc() || end != text.data() + text.size()) fail(fmt::format("not a number: {}", quote_excerpt(text)));
    return v;
  }
  std::size_t index(std::string_view text, std::size_t count) const {
    std::size_t v = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec != std::errc() || end != text.data() + text.size() || v >= count) {
      fail(fmt::format("series {} is not declared before its samples", quote_excerpt(text)));
    }
    return v;
  }
  void expect_fields(const std::vector<std::string_view>& f, std::size_t n) const {
    if (f.size() != n) fail(fmt::format("a {} line has {} fields, not {}", quote_excerpt(f[0]), f.size(), n));
  }
};

/// The series a sample line belongs to, for thinning: "T", "F\tK", "O\tK" or "S\tK\tFIELD";
/// empty for other lines (detections are cut, not thinned).
std::string key_of(std::string_view line) {
  if (line.size() < 2 || line[1] != '\t') return {};
  const char kind = line[0];
  if (kind == 'T') return "T";
  if (kind != 'F' && kind != 'O' && kind != 'S') return {};
  const std::size_t index_end = line.find('\t', 2);
  if (index_end == std::string_view::npos) return {};
  std::string key(line.substr(0, index_end));
  if (kind == 'S') {  // S K t FIELD value: the field without the time
    const std::size_t time_end = line.find('\t', index_end + 1);
    const std::size_t field_end = time_end == std::string_view::npos ? time_end : line.find('\t', time_end + 1);
    if (field_end == std::string_view::npos) return {};
    key.append(line.substr(time_end, field_end - time_end));
  }
  return key;
}

}  // namespace

RunTrace read_trace(const fs::path& file, const TraceReadOptions& options) {
  check_input_file(file, "run trace", std::uintmax_t{16} << 30);
  // Two passes: the sizes of the series first, then every stride-th sample of each, so the trace
  // of a mission-length run is never held whole.
  std::map<std::string, std::pair<std::size_t, std::size_t>> thinning;  // key -> (samples, stride), then seen
  {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError("cannot open the run trace", SourceLocation{file.string()});
    std::string line;
    while (std::getline(in, line)) {
      if (const std::string key = key_of(line); !key.empty()) ++thinning[key].first;
    }
  }
  for (auto& [key, counts] : thinning) {
    const std::size_t n = counts.first;
    counts.second = options.max_samples == 0 || n <= options.max_samples ? 1 : (n + options.max_samples - 1) / options.max_samples;
    counts.first = 0;  // now: samples seen in the second pass
  }
  const auto keep = [&](std::string_view line) {
    auto& [seen, stride] = thinning[key_of(line)];
    return seen++ % stride == 0;
  };

  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError("cannot open the run trace", SourceLocation{file.string()});
  RunTrace trace;
  TraceParser p{file};
  std::string line;
  while (std::getline(in, line)) {
    ++p.line_no;
    if (line.empty()) continue;
    const auto f = split_tabs(line);
    const std::string_view kind = f[0];
    if (p.line_no == 1) {
      if (kind != "vtb-trace" || f.size() != 3 || f[1] != "1") p.fail("not a vtb run trace (no 'vtb-trace 1' header)");
      trace.start_s = p.number(f[2]);
      continue;
    }
    if (kind == "T") {
      p.expect_fields(f, 5);
      if (keep(line)) trace.truth.push_back({p.number(f[1]), p.number(f[2]), p.number(f[3]), p.number(f[4])});
    } else if (kind == "F") {
      p.expect_fields(f, 11);
      const std::size_t k = p.index(f[1], trace.fixes.size());
      if (!keep(line)) continue;
      trace.fixes[k].samples.push_back({p.number(f[2]), p.number(f[3]), p.number(f[4]), f[5] == "1", p.number(f[6]),
                                        p.number(f[7]), p.number(f[8]), p.number(f[9]),
                                        static_cast<int>(p.number(f[10]))});
    } else if (kind == "O") {
      p.expect_fields(f, 6);
      const std::size_t k = p.index(f[1], trace.odometry.size());
      if (keep(line)) trace.odometry[k].samples.push_back({p.number(f[2]), p.number(f[3]), p.number(f[4]), p.number(f[5])});
    } else if (kind == "D") {
      p.expect_fields(f, 7);
      auto& series = trace.detections[p.index(f[1], trace.detections.size())].samples;
      if (series.size() >= options.max_detections) continue;
      series.push_back({p.number(f[2]), p.number(f[3]), p.number(f[4]), p.number(f[5]), std::string(f[6])});
    } else if (kind == "S") {
      p.expect_fields(f, 5);
      auto& fields = trace.statistics[p.index(f[1], trace.statistics.size())].fields;
      if (keep(line)) fields[std::string(f[3])].emplace_back(p.number(f[2]), p.number(f[4]));
    } else if (kind == "P") {
      p.expect_fields(f, 4);
      // A file beside the trace, never a path elsewhere.
      if (f[3].find('/') != std::string_view::npos || f[3].rfind("snapshot-", 0) != 0) {
        p.fail(fmt::format("a snapshot must be a snapshot-*.jpg beside the trace, not {}", quote_excerpt(f[3])));
      }
      trace.snapshots.push_back({std::string(f[1]), p.number(f[2]), std::string(f[3])});
    } else if (kind == "truth") {
      p.expect_fields(f, 2);
      trace.truth_topic = std::string(f[1]);
    } else if (kind == "series") {
      p.expect_fields(f, 5);
      const std::string topic(f[3]), type(f[4]);
      if (f[1] == "fix") {
        trace.fixes.push_back({topic, type, {}});
      } else if (f[1] == "odometry") {
        trace.odometry.push_back({topic, type, {}});
      } else if (f[1] == "detections") {
        trace.detections.push_back({topic, type, {}});
      } else if (f[1] == "statistics") {
        trace.statistics.push_back({topic, {}});
      } else {
        p.fail(fmt::format("unknown series kind {}", quote_excerpt(f[1])));
      }
    } else {
      p.fail(fmt::format("unknown record {}", quote_excerpt(kind)));
    }
  }
  return trace;
}

}  // namespace vtb::experiment
