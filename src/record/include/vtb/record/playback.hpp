#pragma once
// Playback: a recording as a virtual sensor. `playback.mcap` publishes recorded samples on one
// output port per recorded topic (port name = topic, e.g. "laser.scan") at their recorded times,
// in their recorded frames, so every downstream component runs unchanged on recorded or real
// data. It declares the recording's fixed frames again (the metadata "vtb.frames": the sensor
// mounts, world -> map), so a detector finds its laser's mount in a replay as in the run.
//
// `vtb replay FILE --scenario S.yaml` reruns the downstream chain of S on a recording: the
// sources of S whose outputs were recorded (simulated sensors, the simulated robot, and utility
// components that nothing feeds, such as util.random_walk) are replaced by one playback component
// named "replay". It plays the replaced sources' recorded topics and every recorded topic that a
// connection takes from a replaced or absent producer. Its outputs keep their recorded topic
// names (`keep_topics`): on the replay board `laser.scan` is still called `laser.scan` in the
// recording and in `record.topics`, so the scenario's record section selects the same outputs as
// in the original run, and a replay's recording can be replayed again.

#include <memory>
#include <optional>

#include "vtb/board/component.hpp"
#include "vtb/board/registry.hpp"
#include "vtb/record/recording.hpp"

namespace vtb::record {

class Playback final : public Component {
 public:
  explicit Playback(const ComponentContext& ctx);
  void configure() override;
  void start(TimeNs start_time) override;
  void react(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

 private:
  void schedule_next();
  void declare_recorded_frames();

  Param<std::string>& file_ = param<std::string>("file").doc("the recording (MCAP) to play");
  Param<std::string>& topics_ = param("topics", "").doc("comma-separated topics to play; empty = every vtb topic");
  Param<double>& start_s_ = param<double>("start_s", 0.0).unit("s").at_least(0.0).doc("skip this much of the recording");
  Param<double>& end_s_ = param<double>("end_s", 0.0).unit("s").at_least(0.0).doc("stop at this recording time (0 = the end)");
  Param<double>& rate_ = param<double>("rate", 1.0).range(1e-3, 1e6).doc("recorded seconds per sim second");
  Param<bool>& loop_ = param<bool>("loop", false).doc("start over at the end");
  Param<bool>& keep_topics_ = param<bool>("keep_topics", false)
                                  .doc("record (and select in record.topics) each played topic under its recorded "
                                       "name, laser.scan, not as the port replay.laser.scan; vtb replay sets it");

  std::unique_ptr<RecordingReader> reader_;
  std::vector<OutputBase*> ports_;  // by topic index; null for topics not played
  std::vector<std::string> played_;
  std::optional<RecordingReader::Cursor> cursor_;
  std::optional<RecordedSample> pending_;
  TimeNs sim_start_ = 0;
  TimeNs rec_start_ = 0;
  TimeNs rec_end_ = 0;
  TimeNs loop_offset_ = 0;
  std::uint64_t published_ = 0;
  std::uint64_t loops_ = 0;
  [[nodiscard]] TimeNs sim_time_of(TimeNs recorded) const;
};

/// Rewrites `scenario` to replay `recording_path` (see above). Returns the names of the replaced
/// components. Throws InputError when nothing of the scenario can be fed from the recording.
std::vector<std::string> apply_replay(Scenario& scenario, const std::string& recording_path, const Registry& registry);

}  // namespace vtb::record
