#include "vtb/core/suggest.hpp"

#include <gtest/gtest.h>

namespace vtb {
namespace {

TEST(Suggest, EditDistance) {
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(edit_distance("same", "same"), 0u);
}

TEST(Suggest, ClosestName) {
  const std::vector<std::string> names{"sim.laser_2d", "sim.laser_3d", "error.gaussian_noise"};
  EXPECT_EQ(closest_name("sim.laser2d", names), "sim.laser_2d");
  EXPECT_EQ(closest_name("error.gausian_noise", names), "error.gaussian_noise");
  EXPECT_EQ(closest_name("completely_different_thing", names), "");
  EXPECT_EQ(suggestion_for("sim.lsaer_3d", names), "did you mean 'sim.laser_3d'?");
  EXPECT_NE(suggestion_for("zzz", names).find("known:"), std::string::npos);
}

}  // namespace
}  // namespace vtb
