#pragma once
// The component frame shared by the laser landmark detectors (perception.laser_tree_detector,
// perception.laser_rock_detector): one input `scan`, one output `landmarks` (frame base_link) with
// one local landmark map per scan. The laser's mount is not a parameter: it is looked up in the
// board's frame tree by the scan sample's frame (T_base_sensor, once per frame), so it is declared
// once, by the sensor (or by playback, from the recording's "vtb.frames"). A scan in a frame the
// tree does not have is an InputError naming the frame and the frames there are. A derived
// detector binds its parameters to the fields of its Options struct (Component::bind: the
// struct's defaults, one declaration each), validates them in configure() through
// configure_detector(), and detects in detect().

#include <string>
#include <utility>

#include <fmt/format.h>

#include "vtb/board/component.hpp"
#include "vtb/board/frames.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/geometry.hpp"
#include "vtb/perception/detector_options.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::perception {

class LaserLandmarkDetector : public Component {
 public:
  /// Runs detect() on every new scan and publishes its landmarks with the scan's stamp.
  void react(TimeNs now) final;

 protected:
  LaserLandmarkDetector(const ComponentContext& ctx, const std::string& scan_doc, const std::string& landmarks_doc);

  /// Checks `config` (its validate() throws InputError naming the field), with this component's
  /// name and type in the message.
  template <class Options>
  void configure_detector(const Options& options) {
    check_detector_options(*this, options);
  }

  /// The local landmark map of one scan, in base_link; `T_base_sensor` is the laser's mount.
  [[nodiscard]] virtual LandmarkObservations detect(const LaserScan& scan, const Isometry3& T_base_sensor) = 0;

 private:
  Input<LaserScan>& scan_;
  Output<LandmarkObservations>& landmarks_;
  FrameLookup mounts_{std::string(kBaseLinkFrame)};
};

}  // namespace vtb::perception
