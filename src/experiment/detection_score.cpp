#include "vtb/experiment/detection_score.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cstring>
#include <cmath>
#include <limits>
#include <tuple>

#include "vtb/core/error.hpp"
#include "vtb/core/suggest.hpp"
#include "vtb/robot/rover_component.hpp"
#include "vtb/world/world.hpp"

namespace vtb::experiment {

namespace {

constexpr double kGridCell_m = 5.0;

std::int64_t grid_key(double x, double y) {
  const auto ix = static_cast<std::int64_t>(std::floor(x / kGridCell_m));
  const auto iy = static_cast<std::int64_t>(std::floor(y / kGridCell_m));
  return (ix << 32) ^ (iy & 0xFFFFFFFFLL);
}

nlohmann::json optional_json(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

std::vector<std::string> split_classes(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  auto flush = [&] {
    const auto b = cur.find_first_not_of(" \t");
    const auto e = cur.find_last_not_of(" \t");
    if (b != std::string::npos) out.push_back(cur.substr(b, e - b + 1));
    cur.clear();
  };
  for (char ch : text) {
    if (ch == ',') {
      flush();
    } else {
      cur.push_back(ch);
    }
  }
  flush();
  return out;
}

}  // namespace

DetectionHeight parse_detection_height(const std::string& name) {
  if (name == "base") return DetectionHeight::kBase;
  if (name == "scan") return DetectionHeight::kScan;
  throw InputError(fmt::format("detection_height '{}' is neither 'base' nor 'scan'", name), std::nullopt,
                   suggestion_for(name, {"base", "scan"}));
}

void DetectionScoreOptions::validate() const {
  if (classes.empty()) throw InputError("detection_score needs at least one class in 'classes'");
  for (const auto& c : classes) (void)world::parse_object_class(c);
  if (!(gate_m > 0.0) || !std::isfinite(gate_m)) throw InputError(fmt::format("gate_m must be > 0 (got {})", gate_m));
  if (min_beams < 1) throw InputError(fmt::format("min_beams must be >= 1 (got {})", min_beams));
  if (min_pixels < 1) throw InputError(fmt::format("min_pixels must be >= 1 (got {})", min_pixels));
  if (!(min_diameter_m >= 0.0)) throw InputError("min_diameter_m must be >= 0");
  if (!(max_range_m > 0.0)) throw InputError(fmt::format("max_range_m must be > 0 (got {})", max_range_m));
  for (std::size_t i = 0; i < range_bands_m.size(); ++i) {
    if (!(range_bands_m[i] > (i == 0 ? 0.0 : range_bands_m[i - 1])) || !(range_bands_m[i] < max_range_m)) {
      throw InputError(fmt::format("range_bands_m must ascend from above 0 to below max_range_m {} (got {})",
                                   max_range_m, fmt::join(range_bands_m, ", ")));
    }
  }
}

std::optional<double> ClassScore::precision() const {
  const auto n = true_positives + false_positives;
  if (n == 0) return std::nullopt;
  return static_cast<double>(true_positives) / static_cast<double>(n);
}
std::optional<double> ClassScore::recall() const {
  const auto n = true_positives + false_negatives;
  if (n == 0) return std::nullopt;
  return static_cast<double>(true_positives) / static_cast<double>(n);
}
std::optional<double> ClassScore::position_rmse_m() const {
  if (true_positives == 0) return std::nullopt;
  return std::sqrt(sum_sq_position_m2 / static_cast<double>(true_positives));
}
std::optional<double> ClassScore::diameter_rmse_m() const {
  if (true_positives == 0) return std::nullopt;
  return std::sqrt(sum_sq_diameter_m2 / static_cast<double>(true_positives));
}

DetectionScorer::DetectionScorer(const world::LandmarkCatalogue& catalogue, DetectionScoreOptions config)
    : config_(std::move(config)) {
  config_.validate();
  std::vector<world::ObjectClass> classes;
  for (const auto& c : config_.classes) {
    classes.push_back(world::parse_object_class(c));
    scores_[std::string(world::to_string(classes.back()))];
    if (!config_.range_bands_m.empty()) {
      band_scores_[std::string(world::to_string(classes.back()))].resize(config_.range_bands_m.size() + 1);
    }
  }
  for (const auto& l : catalogue.landmarks()) {
    if (std::find(classes.begin(), classes.end(), l.cls) == classes.end()) continue;
    const std::size_t k = landmarks_.size();
    landmarks_.push_back(l);
    class_of_.emplace_back(world::to_string(l.cls));
    index_of_id_[l.id] = k;
    grid_[grid_key(l.position.x(), l.position.y())].push_back(k);
  }
}

ClassScore* DetectionScorer::band(const std::string& cls, double range_m) {
  const auto it = band_scores_.find(cls);
  if (it == band_scores_.end()) return nullptr;
  const auto& edges = config_.range_bands_m;
  const auto k = static_cast<std::size_t>(std::lower_bound(edges.begin(), edges.end(), range_m) - edges.begin());
  return &it->second[k];
}

std::vector<std::size_t> DetectionScorer::candidates_near(const Vec2& p, double radius) const {
  std::vector<std::size_t> out;
  const auto reach = static_cast<std::int64_t>(std::ceil(radius / kGridCell_m));
  const auto cx = static_cast<std::int64_t>(std::floor(p.x() / kGridCell_m));
  const auto cy = static_cast<std::int64_t>(std::floor(p.y() / kGridCell_m));
  for (std::int64_t ix = cx - reach; ix <= cx + reach; ++ix) {
    for (std::int64_t iy = cy - reach; iy <= cy + reach; ++iy) {
      const auto it = grid_.find((ix << 32) ^ (iy & 0xFFFFFFFFLL));
      if (it == grid_.end()) continue;
      for (std::size_t k : it->second) {
        if ((landmarks_[k].position.head<2>() - p).norm() <= radius) out.push_back(k);
      }
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

template <class Qualifies>
void DetectionScorer::visible_from_ids(std::int64_t min_count, const Qualifies& qualifies,
                                       std::vector<std::size_t>& visible) {
  std::sort(ids_.begin(), ids_.end());
  for (std::size_t a = 0; a < ids_.size();) {
    std::size_t b = a;
    while (b < ids_.size() && ids_[b] == ids_[a]) ++b;
    if (static_cast<std::int64_t>(b - a) >= min_count) {
      const auto it = index_of_id_.find(ids_[a]);
      if (it != index_of_id_.end() && qualifies(it->second)) visible.push_back(it->second);
    }
    a = b;
  }
  std::sort(visible.begin(), visible.end());
}

void DetectionScorer::add_frame(const LandmarkObservations& detections, const Isometry3& T_world_base,
                                const IdealScan* ideal, const IdealImage* image) {
  if (config_.detection_height == DetectionHeight::kScan && ideal == nullptr) {
    throw InputError("detection_height 'scan' needs the ideal scan (its sensor's height)", std::nullopt,
                     "connect the ideal scan of the detector's laser to the score's input 'scan'");
  }
  ++frames_;
  const Vec2 robot = T_world_base.translation().head<2>();
  const LaserScan* ideal_scan = ideal != nullptr ? &ideal->scan : nullptr;

  // Visible landmarks (indices, ascending).
  std::vector<std::size_t> visible_list;
  auto qualifies = [&](std::size_t k) {
    const auto& l = landmarks_[k];
    return l.diameter_m >= config_.min_diameter_m && (l.position.head<2>() - robot).norm() <= config_.max_range_m;
  };
  if (ideal_scan != nullptr) {
    ids_.clear();
    const bool by_height = config_.min_hit_height_m > 0.0;
    const Isometry3 T_world_sensor = T_world_base * ideal->T_base_sensor;
    const std::size_t n = std::min(ideal_scan->object_id.size(), ideal_scan->range_m.size());
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t id = ideal_scan->object_id[i];
      if (id == 0) continue;
      if (by_height) {
        const auto it = index_of_id_.find(id);
        if (it == index_of_id_.end() || !ideal_scan->has_return(i) || ideal_scan->azimuth_rad.size() <= i ||
            ideal_scan->elevation_rad.size() <= i) {
          continue;
        }
        const Vec3 p = T_world_sensor * ideal_scan->point(i);
        if (p.z() - landmarks_[it->second].position.z() < config_.min_hit_height_m) continue;
      }
      ids_.push_back(id);
    }
    visible_from_ids(config_.min_beams, qualifies, visible_list);
  } else if (image != nullptr) {
    const Image& im = image->object_ids;
    if (im.encoding != "32SC1") {
      throw InputError(fmt::format("an object-id image must be 32SC1 (got {})", im.encoding), std::nullopt,
                       "connect a simulated camera's object_id output");
    }
    ids_.clear();
    for (std::uint32_t v = 0; v < im.height; ++v) {
      for (std::uint32_t u = 0; u < im.width; ++u) {
        std::uint32_t id = 0;
        std::memcpy(&id, im.data.data() + static_cast<std::size_t>(v) * im.step + 4U * u, sizeof id);
        if (id != world::kTerrainId && id != world::kNoObjectId) ids_.push_back(id);
      }
    }
    visible_from_ids(config_.min_pixels, qualifies, visible_list);
  } else {
    for (std::size_t k : candidates_near(robot, config_.max_range_m)) {
      if (qualifies(k)) visible_list.push_back(k);
    }
  }
  auto is_visible = [&](std::size_t k) { return std::binary_search(visible_list.begin(), visible_list.end(), k); };

  // Detections in the world frame.
  struct Det {
    Vec2 p;
    std::string cls;
    double diameter;
    std::uint32_t truth_id;
  };
  std::vector<Det> dets;
  const double height_m = config_.detection_height == DetectionHeight::kScan ? ideal->T_base_sensor.translation().z() : 0.0;
  for (const auto& o : detections.landmarks) {
    if (!std::isfinite(o.x_m) || !std::isfinite(o.y_m)) {
      ++invalid_;
      continue;
    }
    if (scores_.find(o.landmark_class) == scores_.end()) {
      ++unscored_;
      continue;
    }
    const Vec3 p = T_world_base * Vec3(o.x_m, o.y_m, height_m);
    dets.push_back({p.head<2>(), o.landmark_class, o.diameter_m, o.truth_id});
  }

  // Candidate pairs within the gate, nearest first; greedy one-to-one.
  struct Pair {
    double d;
    std::size_t det;
    std::size_t lm;
  };
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < dets.size(); ++i) {
    for (std::size_t k : candidates_near(dets[i].p, config_.gate_m)) {
      if (class_of_[k] != dets[i].cls) continue;
      pairs.push_back({(landmarks_[k].position.head<2>() - dets[i].p).norm(), i, k});
    }
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const Pair& a, const Pair& b) { return std::tie(a.d, a.det, a.lm) < std::tie(b.d, b.det, b.lm); });
  std::vector<char> det_used(dets.size(), 0);
  std::unordered_map<std::size_t, char> lm_used;
  for (const Pair& p : pairs) {
    if (det_used[p.det] != 0 || lm_used[p.lm] != 0) continue;
    det_used[p.det] = 1;
    lm_used[p.lm] = 1;
    const double range = (landmarks_[p.lm].position.head<2>() - robot).norm();
    for (ClassScore* s : {&scores_[dets[p.det].cls], band(dets[p.det].cls, range)}) {
      if (s == nullptr) continue;
      if (is_visible(p.lm)) {
        ++s->true_positives;
        s->sum_sq_position_m2 += p.d * p.d;
        const double dd = dets[p.det].diameter - landmarks_[p.lm].diameter_m;
        s->sum_sq_diameter_m2 += dd * dd;
        if (dets[p.det].truth_id == landmarks_[p.lm].id) ++s->truth_id_agree;
      } else {
        ++s->ignored;
      }
    }
  }
  for (std::size_t i = 0; i < dets.size(); ++i) {
    if (det_used[i] != 0) continue;
    ++scores_[dets[i].cls].false_positives;
    if (ClassScore* s = band(dets[i].cls, (dets[i].p - robot).norm())) ++s->false_positives;
  }
  for (std::size_t k : visible_list) {
    if (lm_used[k] != 0) continue;
    ++scores_[class_of_[k]].false_negatives;
    if (ClassScore* s = band(class_of_[k], (landmarks_[k].position.head<2>() - robot).norm())) ++s->false_negatives;
  }
}

nlohmann::json DetectionScorer::report(const std::string& prefix) const {
  nlohmann::json metrics = nlohmann::json::object();
  nlohmann::json classes = nlohmann::json::object();
  for (const auto& [cls, s] : scores_) {
    metrics[fmt::format("{}_precision_{}", prefix, cls)] = optional_json(s.precision());
    metrics[fmt::format("{}_recall_{}", prefix, cls)] = optional_json(s.recall());
    metrics[fmt::format("{}_position_rmse_{}_m", prefix, cls)] = optional_json(s.position_rmse_m());
    metrics[fmt::format("{}_diameter_rmse_{}_m", prefix, cls)] = optional_json(s.diameter_rmse_m());
    classes[cls] = {{"true_positives", s.true_positives},
                    {"false_positives", s.false_positives},
                    {"false_negatives", s.false_negatives},
                    {"ignored", s.ignored},
                    {"truth_id_agreement",
                     s.true_positives > 0 ? nlohmann::json(static_cast<double>(s.truth_id_agree) /
                                                           static_cast<double>(s.true_positives))
                                          : nlohmann::json()}};
    if (const auto b = band_scores_.find(cls); b != band_scores_.end()) {
      nlohmann::json bands = nlohmann::json::array();
      for (std::size_t k = 0; k < b->second.size(); ++k) {
        const ClassScore& bs = b->second[k];
        bands.push_back({{"from_m", k == 0 ? 0.0 : config_.range_bands_m[k - 1]},
                         {"to_m", k < config_.range_bands_m.size() ? config_.range_bands_m[k] : config_.max_range_m},
                         {"true_positives", bs.true_positives},
                         {"false_positives", bs.false_positives},
                         {"false_negatives", bs.false_negatives},
                         {"precision", optional_json(bs.precision())},
                         {"recall", optional_json(bs.recall())},
                         {"position_rmse_m", optional_json(bs.position_rmse_m())},
                         {"diameter_rmse_m", optional_json(bs.diameter_rmse_m())}});
      }
      classes[cls]["range_bands"] = std::move(bands);
    }
  }
  return {{"metrics", metrics},
          {"classes", classes},
          {"frames", frames_},
          {"unscored_detections", unscored_},
          {"invalid_detections", invalid_}};
}

// ---- component ----

DetectionScore::DetectionScore(const ComponentContext& ctx)
    : Component(ctx),
      classes_(param<std::string>("classes", "tree").doc("scored classes, comma-separated (tree, rock, ...)")),
      gate_(param<double>("gate_m", 1.0).unit("m").range(1e-6, 1e4).doc("largest detection-to-landmark distance of a match")),
      min_beams_(param<std::int64_t>("min_beams", 3).range(1, 1000000).doc("ideal-scan beams on a landmark that make it visible")),
      min_pixels_(param<std::int64_t>("min_pixels", 50).range(1, 100000000)
                      .doc("pixels of the truth object-id image on a landmark that make it visible")),
      min_diameter_(param<double>("min_diameter_m", 0.0).unit("m").range(0.0, 1e4).doc("smaller landmarks are never counted as visible")),
      max_range_(param<double>("max_range_m", 30.0).unit("m").range(1e-6, 1e6).doc("farther landmarks are never counted as visible")),
      detection_height_(param<std::string>("detection_height", "base").one_of({"base", "scan"})
                            .doc("base_link height of the detections: base (z 0, on the base plane) or scan (the z of "
                                 "the scan sensor's mount, from the frame tree: a 2D tree detector's cut; needs `scan`)")),
      min_hit_height_(param<double>("min_hit_height_m", 0.0).unit("m").range(0.0, 100.0)
                          .doc("only ideal-scan hits this high above the landmark's base count for visibility (0: all)")),
      range_bands_(param<std::vector<double>>("range_bands_m", {}).unit("m")
                       .doc("upper edges of range bands (ascending; the last band reaches max_range_m): each class "
                            "is also scored per band (report only; empty: none)")),
      prefix_(param<std::string>("prefix", "").doc("metric name prefix (default: the component name)")) {
  truth_.set_source_role(OutputRole::kGroundTruth);
}

void DetectionScore::configure() {
  DetectionScoreOptions config;
  config.classes = split_classes(classes_.value());
  config.gate_m = gate_.value();
  config.min_beams = min_beams_.value();
  config.min_pixels = min_pixels_.value();
  config.min_diameter_m = min_diameter_.value();
  config.max_range_m = max_range_.value();
  config.detection_height = height_ = parse_detection_height(detection_height_.value());
  config.min_hit_height_m = min_hit_height_.value();
  config.range_bands_m = range_bands_.value();
  const world::World* w = resources() != nullptr ? resources()->find<const world::World>() : nullptr;
  if (w == nullptr) {
    throw InputError(fmt::format("{} ({}) scores against the world's truth catalogue, but there is no world", name(), type()),
                     std::nullopt, "add a 'world' section to the scenario");
  }
  try {
    scorer_.emplace(w->catalogue(), std::move(config));
  } catch (const InputError& e) {
    throw InputError(fmt::format("{} ({}): {}", name(), type(), e.message()), std::nullopt, e.suggestion());
  }
}

void DetectionScore::start(TimeNs) {
  if (!truth_.connected()) {
    throw InputError(fmt::format("'{}' ({}) has no truth: its input 'truth' is not connected", name(), type()),
                     std::nullopt, fmt::format("add 'rover.truth -> {}.truth' or a 'robot' section", name()));
  }
  if (height_ == DetectionHeight::kScan && !scan_.connected()) {
    throw InputError(fmt::format("'{}' ({}): detection_height 'scan' needs the ideal scan on input 'scan'", name(), type()),
                     std::nullopt, fmt::format("connect the detector laser's ideal scan: 'LASER.scan -> {}.scan'", name()));
  }
}

namespace {
/// The newest of `samples` stamped `stamp`, or nullptr.
template <class T>
const Sample<T>* with_stamp(const std::deque<Sample<T>>& samples, TimeNs stamp) {
  const Sample<T>* found = nullptr;
  for (const auto& s : samples) {
    if (s.stamp == stamp) found = &s;
  }
  return found;
}
}  // namespace

void DetectionScore::react(TimeNs) {
  for (auto& s : scan_.take()) {
    scans_.push_back(std::move(s));
    if (scans_.size() > 8) scans_.pop_front();
  }
  for (auto& s : object_id_.take()) {
    images_.push_back(std::move(s));
    if (images_.size() > 8) images_.pop_front();
  }
  detections_.consume([&](const Sample<LandmarkObservations>& d) {
    const auto truth = truth_.peek_latest();
    if (!truth) {
      ++frames_without_truth_;
      return;
    }
    const Isometry3 pose = robot::to_isometry(truth->value());
    if (!scan_.connected() && object_id_.connected()) {
      const Sample<Image>* image = with_stamp(images_, d.stamp);
      if (image == nullptr) {
        ++frames_without_image_;
        return;
      }
      const IdealImage ideal{image->value()};
      scorer_->add_frame(d.value(), pose, nullptr, &ideal);
      return;
    }
    if (!scan_.connected()) {
      scorer_->add_frame(d.value(), pose, nullptr);
      return;
    }
    const Sample<LaserScan>* scan = with_stamp(scans_, d.stamp);
    if (scan == nullptr) {
      ++frames_without_scan_;
      return;
    }
    const IdealScan ideal{scan->value(), mounts_.T_target(frames(), scan->frame)};
    scorer_->add_frame(d.value(), pose, &ideal);
  });
  (void)truth_.latest();  // mark read (the newest is what counts)
}

nlohmann::json DetectionScore::report() const {
  if (!scorer_) return nlohmann::json::object();
  nlohmann::json r = scorer_->report(prefix_.value().empty() ? name() : prefix_.value());
  r["frames_without_truth"] = frames_without_truth_;
  r["frames_without_scan"] = frames_without_scan_;
  r["frames_without_image"] = frames_without_image_;
  return r;
}

}  // namespace vtb::experiment
