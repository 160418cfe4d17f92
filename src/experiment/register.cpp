#include "vtb/experiment/register.hpp"

#include "vtb/board/registry.hpp"
#include "vtb/experiment/detection_score.hpp"
#include "vtb/experiment/localization_metrics.hpp"
#include "vtb/experiment/odometry_drift.hpp"

namespace vtb {

void register_experiment_types(Registry& registry) {
  registry.add_component<experiment::LocalizationMetricsComponent>(
      "experiment.localization_metrics", ComponentKind::kExperiment,
      "scores a localizer's pose stream (estimate, e.g. the Visual GPS output) against the ground truth (truth): "
      "ATE RMSE / median / max / final error after the first convergence, heading RMSE, RPE per 10 m, NEES, "
      "convergence time and the time in each mode, into summary.json's metrics");
  registry.add_component<experiment::OdometryDriftComponent>(
      "experiment.odometry_drift", ComponentKind::kExperiment,
      "Scores an odometry's composed pose (e.g. perception.stereo_vo's) against the ground truth as the KITTI "
      "benchmark does: translation drift [%] and rotation drift [deg/m] averaged over segments of given lengths, "
      "and the per-frame relative pose error, into summary.json's metrics");
  registry.add_component<experiment::DetectionScore>(
      "experiment.detection_score", ComponentKind::kExperiment,
      "Scores a detector against the simulation truth: detections matched one-to-one to the nearest catalogue "
      "landmark of their class within a gate; landmarks in view (enough ideal-scan beams) count for recall. "
      "Reports precision, recall, position and diameter RMSE per class as metrics.");
}

}  // namespace vtb
