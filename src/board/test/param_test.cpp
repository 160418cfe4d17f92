#include <gtest/gtest.h>

#include "vtb/board/param.hpp"
#include "vtb/core/error.hpp"

namespace vtb {
namespace {

TEST(Params, RangesAndTypesAreChecked) {
  Param<double> range("max_range_m", 30.0);
  range.range(0.1, 100.0).unit("m");
  range.set_json(50);
  EXPECT_EQ(range.value(), 50.0);
  EXPECT_THROW(range.set_json(200.0), InputError);
  EXPECT_THROW(range.set_json("far"), InputError);
  EXPECT_EQ(range.value(), 50.0) << "a rejected value must not change the parameter";
  EXPECT_EQ(range.range_text(), "[0.1, 100]");

  Param<std::int64_t> beams("beams", std::int64_t{180});
  beams.at_least(1);
  beams.set_json(361);
  EXPECT_EQ(beams.value(), 361);
  EXPECT_THROW(beams.set_json(2.5), InputError);
  EXPECT_THROW(beams.set_json(0), InputError);

  Param<bool> flag("flag", true);
  EXPECT_THROW(flag.set_json(1), InputError);

  Param<std::string> mode("mode", std::string("a"));
  mode.one_of({"a", "b"});
  EXPECT_THROW(mode.set_json("c"), InputError);
  mode.set_json("b");
  EXPECT_EQ(mode.value(), "b");

  Param<std::vector<double>> list("weights", std::vector<double>{1.0});
  list.range(0.0, 1.0);
  list.set_json(nlohmann::json::array({0.1, 0.2}));
  EXPECT_EQ(list.value().size(), 2u);
  EXPECT_THROW(list.set_json(nlohmann::json::array({0.1, 2.0})), InputError);
}

TEST(Params, RequiredWithoutDefault) {
  Param<double> size("size_m");
  EXPECT_TRUE(size.required());
  EXPECT_FALSE(size.has_value());
  size.set_json(1.0);
  EXPECT_TRUE(size.has_value());
}

TEST(Params, NonFiniteNumbersAreRejected) {
  Param<double> x("x", 0.0);
  EXPECT_THROW(x.set(std::numeric_limits<double>::quiet_NaN()), InputError);
  EXPECT_THROW(x.set(std::numeric_limits<double>::infinity()), InputError);
}

}  // namespace
}  // namespace vtb
