// A shortened MRCLAM evaluation (robot 1, first 300 s) when the dataset is present.
#include <gtest/gtest.h>

#include <filesystem>

#include "mrclam.hpp"

using namespace vtb::localization;

TEST(Mrclam, Robot1First300Seconds) {
  const auto dir = mrclam::default_directory();
  if (!std::filesystem::exists(dir / "Robot1_Odometry.dat")) GTEST_SKIP() << "MRCLAM data not found at " << dir;
  const auto data = mrclam::load(dir);
  auto options = mrclam::tuned_options();
  options.duration_s = 300.0;
  for (auto identities : {mrclam::Identities::known, mrclam::Identities::hidden}) {
    const auto r = mrclam::evaluate(data, 1, identities, options);
    ASSERT_TRUE(r.converged) << mrclam::to_string(identities);
    EXPECT_LT(r.convergence_time_s, 60.0) << mrclam::to_string(identities);
    // Regression guards, not the evaluation targets (see mrclam_eval): the first 300 s contain
    // an 80 s pause of sightings. Measured: known 0.184 m, hidden 0.337 m (seed 1).
    EXPECT_LT(r.rmse_m, identities == mrclam::Identities::known ? 0.25 : 0.45) << mrclam::to_string(identities);
    RecordProperty(std::string("rmse_") + mrclam::to_string(identities), std::to_string(r.rmse_m));
  }
}
