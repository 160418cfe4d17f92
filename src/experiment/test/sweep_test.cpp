// Sweep files, run expansion, shards, samples, ranking, CSV and the SVG plots.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "vtb/core/error.hpp"
#include "vtb/experiment/sweep_html.hpp"
#include "vtb/experiment/svg_plot.hpp"
#include "vtb/experiment/sweep_results.hpp"
#include "vtb/experiment/sweep_spec.hpp"

namespace vtb::experiment {
namespace {

namespace fs = std::filesystem;

/// A sweep file beside the repository's scenarios, so `scenario:` resolves.
const fs::path kSweepPath = fs::path(VTB_SOURCE_DIR) / "sweeps" / "unit-test.yaml";

SweepSpec parse(const std::string& text) { return parse_sweep(text, kSweepPath); }

const std::string kBase = "scenario: ../scenarios/board-demo.yaml\nrank: {metric: count.rms, goal: min}\n";

std::string error_of(const std::string& text) {
  try {
    (void)parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(SweepSpec, GridIsTheCartesianProductTimesSeeds) {
  const SweepSpec s = parse(kBase + "seeds: [3, 4]\nduration: 5\nparameters:\n  grid:\n    walk.sigma: [0.1, 0.2, 0.3]\n"
                                    "    offset.value: [0, 1.5]\n");
  EXPECT_EQ(s.parameters, (std::vector<std::string>{"walk.sigma", "offset.value"}));
  ASSERT_EQ(s.sets.size(), 6u);
  EXPECT_EQ(s.sets[0].assignments(), (std::vector<std::string>{"walk.sigma=0.1", "offset.value=0"}));
  EXPECT_EQ(s.sets[1].assignments(), (std::vector<std::string>{"walk.sigma=0.1", "offset.value=1.5"}));
  EXPECT_EQ(s.sets[5].assignments(), (std::vector<std::string>{"walk.sigma=0.3", "offset.value=1.5"}));
  EXPECT_EQ(*s.duration_s, 5.0);
  EXPECT_EQ(s.scenario, fs::path(VTB_SOURCE_DIR) / "scenarios" / "board-demo.yaml");
  const auto runs = expand_runs(s);
  ASSERT_EQ(runs.size(), 12u);
  EXPECT_EQ(runs[0].seed, 3u);
  EXPECT_EQ(runs[1].seed, 4u);
  EXPECT_EQ(runs[1].set_id, runs[0].set_id);
  EXPECT_EQ(runs[2].set_index, 1u);
  std::set<std::string> ids;
  for (const auto& r : runs) ids.insert(r.id);
  EXPECT_EQ(ids.size(), runs.size()) << "run ids are unique";
}

TEST(SweepSpec, RunIdsDependOnValuesAndSeedNotOnPosition) {
  const SweepSpec a = parse(kBase + "seeds: [1, 2]\nparameters:\n  grid:\n    walk.sigma: [0.1, 0.2]\n");
  const SweepSpec b = parse(kBase + "seeds: [2]\nparameters:\n  list:\n    - {walk.sigma: 0.2}\n");
  const auto ra = expand_runs(a);
  const auto rb = expand_runs(b);
  EXPECT_EQ(rb[0].id, ra[3].id) << "walk.sigma=0.2 with seed 2 has one id wherever it appears";
  EXPECT_NE(ra[0].set_id, ra[2].set_id);
  EXPECT_EQ(ra[0].id, ra[0].set_id + "-s1");
}

TEST(SweepSpec, FingerprintsSeparateTheBaseFromTheSets) {
  const SweepSpec a = parse(kBase + "seeds: [1, 2]\nparameters:\n  grid:\n    walk.sigma: [0.1, 0.2]\n");
  const SweepSpec more = parse(kBase + "seeds: [1, 2, 3]\nparameters:\n  grid:\n    walk.sigma: [0.1, 0.2]\n");
  const SweepSpec longer = parse(kBase + "duration: 30\nseeds: [1, 2]\nparameters:\n  grid:\n    walk.sigma: [0.1, 0.2]\n");
  EXPECT_EQ(a.fingerprint(), parse(kBase + "seeds: [1, 2]\nparameters:\n  grid:\n    walk.sigma: [0.1, 0.2]\n").fingerprint());
  EXPECT_NE(a.fingerprint(), more.fingerprint()) << "shards of these two do not merge";
  EXPECT_EQ(a.base_fingerprint(), more.base_fingerprint()) << "but one resumes the other's runs";
  EXPECT_NE(a.base_fingerprint(), longer.base_fingerprint()) << "runs of another duration are not reused";
}

TEST(SweepSpec, ListsKeepTheirOrderAndDuplicatesAreDropped) {
  const SweepSpec s = parse(kBase + "parameters:\n  grid: {walk.sigma: [0.1]}\n  list:\n    - {offset.value: 2, walk.sigma: 0.5}\n"
                                    "    - {walk.sigma: 0.1}\n");
  ASSERT_EQ(s.sets.size(), 2u) << "the second list entry repeats the grid's set";
  EXPECT_EQ(s.sets[1].assignments(), (std::vector<std::string>{"walk.sigma=0.5", "offset.value=2"}))
      << "values follow the parameters' order of first appearance";
  EXPECT_EQ(s.seeds, (std::vector<std::uint64_t>{1}));
}

TEST(SweepSpec, RandomAndLatinHypercubeStayInTheirRanges) {
  const SweepSpec s = parse(kBase + "parameters:\n  latin_hypercube:\n    count: 10\n    seed: 5\n"
                                    "    ranges: {walk.sigma: [0.5, 1.5], walk.rate_hz: [10, 20, int]}\n");
  ASSERT_EQ(s.sets.size(), 10u);
  std::vector<int> strata(10, 0);
  for (const auto& set : s.sets) {
    const double sigma = set.values[0].second.get<double>();
    ASSERT_TRUE(set.values[1].second.is_number_integer()) << "integer bounds give integers";
    const auto rate = set.values[1].second.get<int>();
    EXPECT_GE(sigma, 0.5);
    EXPECT_LT(sigma, 1.5);
    EXPECT_GE(rate, 10);
    EXPECT_LE(rate, 20);
    ++strata[static_cast<std::size_t>((sigma - 0.5) * 10.0)];
  }
  EXPECT_EQ(strata, std::vector<int>(10, 1)) << "a Latin hypercube puts one sample in each tenth";
  const SweepSpec again = parse(kBase + "parameters:\n  latin_hypercube:\n    count: 10\n    seed: 5\n"
                                        "    ranges: {walk.sigma: [0.5, 1.5], walk.rate_hz: [10, 20, int]}\n");
  EXPECT_EQ(again.sets[3].values, s.sets[3].values) << "same seed, same samples";
  const SweepSpec r = parse(kBase + "parameters:\n  random: {count: 4, seed: 6, ranges: {walk.sigma: [0, 1]}}\n");
  ASSERT_EQ(r.sets.size(), 4u) << "integer-looking bounds still give real values without 'int'";
  EXPECT_TRUE(r.sets[0].values[0].second.is_number_float());
}

TEST(SweepSpec, UnitSamplesAreUniformOnAverage) {
  const auto points = unit_samples(20000, 2, 9, false);
  double sum = 0.0;
  for (const auto& p : points) {
    sum += p[0];
    EXPECT_GE(p[0], 0.0);
    EXPECT_LT(p[0], 1.0);
  }
  // mean of U(0,1): 0.5, standard error 0.289/sqrt(20000) = 0.002; 5 sigma
  EXPECT_NEAR(sum / 20000.0, 0.5, 0.01);
}

TEST(SweepSpec, BadInputNamesTheLineAndSuggests) {
  EXPECT_NE(error_of(kBase + "paramters:\n  grid: {walk.sigma: [1]}\n").find("unit-test.yaml:3:1"), std::string::npos);
  EXPECT_NE(error_of(kBase + "paramters:\n  grid: {walk.sigma: [1]}\n").find("did you mean 'parameters'"), std::string::npos);
  EXPECT_NE(error_of(kBase + "parameters:\n  grid: {walk.sigma: 1}\n").find("unit-test.yaml:4"), std::string::npos);
  EXPECT_NE(error_of(kBase + "parameters:\n  gird: {walk.sigma: [1]}\n").find("did you mean 'grid'"), std::string::npos);
  EXPECT_NE(error_of(kBase + "parameters:\n  grid: {sigma: [1]}\n").find("component.param"), std::string::npos);
  EXPECT_NE(error_of("scenario: ../scenarios/board-demo.yaml\nrank: {metric: m, goal: smallest}\nparameters: {grid: {a.b: [1]}}\n")
                .find("min or max"),
            std::string::npos);
  EXPECT_NE(error_of("scenario: nowhere.yaml\nrank: m\nparameters: {grid: {a.b: [1]}}\n").find("does not exist"), std::string::npos);
  EXPECT_NE(error_of(kBase + "seeds: [1, 1]\nparameters: {grid: {a.b: [1]}}\n").find("twice"), std::string::npos);
  EXPECT_NE(error_of(kBase + "parameters:\n  random: {count: 3, ranges: {a.b: [2, 1]}}\n").find("low < high"), std::string::npos);
  EXPECT_NE(error_of(kBase + "parameters: [\n").find("not valid YAML"), std::string::npos);
}

TEST(Shard, PartitionsTheRunsDisjointly) {
  EXPECT_EQ(parse_shard("1/3").index, 1u);
  EXPECT_EQ(parse_shard("1/3").count, 3u);
  EXPECT_THROW((void)parse_shard("3/3"), InputError);
  EXPECT_THROW((void)parse_shard("-1/3"), InputError);
  EXPECT_THROW((void)parse_shard("1"), InputError);
  EXPECT_THROW((void)parse_shard("1/0"), InputError);
  EXPECT_THROW((void)parse_shard("a/2"), InputError);
  for (std::size_t i = 0; i < 20; ++i) {
    int owners = 0;
    for (std::size_t k = 0; k < 3; ++k) owners += Shard{k, 3}.contains(i) ? 1 : 0;
    EXPECT_EQ(owners, 1) << "run " << i << " belongs to exactly one shard";
  }
}

RunRecord record(const std::string& set, std::uint64_t seed, double value, RunStatus status = RunStatus::kOk) {
  RunRecord r;
  r.run.set_id = set;
  r.run.seed = seed;
  r.run.id = set + "-s" + std::to_string(seed);
  r.parameters = {{"a.x", set == "pA" ? 1.0 : 2.0}};
  r.status = status;
  if (status == RunStatus::kOk) r.metrics["m"] = value;
  r.metrics["wall_time_s"] = 0.5;
  return r;
}

SweepResults two_sets(Goal goal) {
  SweepResults res;
  res.parameters = {"a.x"};
  res.rank_metric = "m";
  res.goal = goal;
  res.seeds = {1, 2, 3};
  // pA: 1, 2, 6 (mean 3, sample std sqrt(7) = 2.6458, worst 6 / 1); pB: 2, 3, 4 (mean 3... no: 2.5 below)
  for (const auto& [s, seed, v] : std::vector<std::tuple<std::string, std::uint64_t, double>>{
           {"pA", 1, 1.0}, {"pA", 2, 2.0}, {"pA", 3, 6.0}, {"pB", 1, 2.0}, {"pB", 2, 2.5}, {"pB", 3, 3.0}}) {
    res.runs.push_back(record(s, seed, v));
  }
  for (std::size_t i = 0; i < res.runs.size(); ++i) res.runs[i].run.index = i;
  return res;
}

TEST(Ranking, MeanStdAndWorstOverSeeds) {
  const auto ranked = rank_sets(two_sets(Goal::kMinimize));
  ASSERT_EQ(ranked.size(), 2u);
  EXPECT_EQ(ranked[0].set_id, "pB");  // mean 2.5 < 3
  EXPECT_DOUBLE_EQ(*ranked[0].mean, 2.5);
  EXPECT_DOUBLE_EQ(*ranked[0].std, 0.5);
  EXPECT_DOUBLE_EQ(*ranked[0].worst, 3.0);
  EXPECT_DOUBLE_EQ(*ranked[1].mean, 3.0);
  EXPECT_NEAR(*ranked[1].std, std::sqrt(7.0), 1e-12);
  EXPECT_DOUBLE_EQ(*ranked[1].worst, 6.0);
  EXPECT_TRUE(ranked[0].complete);
  const auto maxed = rank_sets(two_sets(Goal::kMaximize));
  EXPECT_EQ(maxed[0].set_id, "pA");
  EXPECT_DOUBLE_EQ(*maxed[0].worst, 1.0);
}

TEST(Ranking, ASetWithAFailedRunCannotBeBest) {
  SweepResults res = two_sets(Goal::kMinimize);
  res.runs[4] = record("pB", 2, 0.0, RunStatus::kFailed);
  const auto ranked = rank_sets(res);
  EXPECT_EQ(ranked[0].set_id, "pA");
  EXPECT_FALSE(ranked[1].complete);
  EXPECT_EQ(ranked[1].failed, 1u);
  EXPECT_EQ(ranked[1].ok, 2u);
}

TEST(ResultsCsv, StableColumnsAndQuoting) {
  SweepResults res = two_sets(Goal::kMinimize);
  res.runs[1].status = RunStatus::kFailed;
  res.runs[1].metrics.erase("m");
  res.runs[1].reason = "exit status 2: bad, \"very\" bad";
  res.runs[0].metrics["alpha"] = std::nullopt;
  const std::string csv = results_csv(res);
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_EQ(header, "id,set,seed,a.x,status,wall_time_s,real_time_factor,alpha,m,reason,log");
  EXPECT_NE(csv.find("pA-s1,pA,1,1.0,ok,0.5,,,1,,\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\"exit status 2: bad, \"\"very\"\" bad\""), std::string::npos);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7);
}

TEST(ResultsJson, RoundTripsAndMergeChecksTheSweep) {
  SweepResults res = two_sets(Goal::kMaximize);
  res.fingerprint = "f1";
  res.total_runs = 6;
  res.shards = {"0/1"};
  res.runs[2].metrics["m"] = 0.1 + 0.2;  // a value that needs all its digits
  const SweepResults back = results_from_json(to_json(res), "x.json");
  EXPECT_EQ(results_csv(back), results_csv(res));
  EXPECT_EQ(back.goal, Goal::kMaximize);

  SweepResults a = res, b = res;
  a.runs.erase(a.runs.begin() + 3, a.runs.end());
  b.runs.erase(b.runs.begin(), b.runs.begin() + 3);
  a.shards = {"0/2"};
  b.shards = {"1/2"};
  const SweepResults merged = merge_results({b, a});
  EXPECT_EQ(results_csv(merged), results_csv(res));
  EXPECT_EQ(merged.shards, (std::vector<std::string>{"1/2", "0/2"}));
  b.fingerprint = "f2";
  EXPECT_THROW((void)merge_results({a, b}), InputError);
}

TEST(Svg, NiceTicksCoverTheRange) {
  EXPECT_EQ(nice_ticks(0.0, 1.0), (std::vector<double>{0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0}));
  const auto t = nice_ticks(-3.7, 12.2);
  EXPECT_EQ(t, (std::vector<double>{0.0, 5.0, 10.0}));  // raw step 3.18 rounds up to 5
  EXPECT_EQ(nice_ticks(-0.013, 0.021), (std::vector<double>{-0.01, 0.0, 0.01, 0.02}));
  EXPECT_EQ(nice_ticks(2.0, 2.0), (std::vector<double>{2.0})) << "an empty range gives its one value";
}

TEST(Svg, ScatterHasAxesTicksLabelsAndOnePointPerValue) {
  ScatterPlot plot;
  plot.title = "m vs a.x";
  plot.x_label = "a.x";
  plot.y_label = "m <units>";
  plot.points = {{1.0, 2.0, false, "r1"}, {2.0, 3.0, true, "r2"}, {3.0, 2.5, false, "r3"}};
  const std::string svg = scatter_svg(plot);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  std::size_t circles = 0;
  for (auto at = svg.find("<circle"); at != std::string::npos; at = svg.find("<circle", at + 1)) ++circles;
  EXPECT_EQ(circles, 3u);
  EXPECT_NE(svg.find("class=\"pt best\""), std::string::npos);
  EXPECT_NE(svg.find("m &lt;units&gt;"), std::string::npos) << "labels are escaped";
  EXPECT_NE(svg.find(">2.5</text>"), std::string::npos) << "a y tick label";
  EXPECT_NE(svg.find("rotate(-90"), std::string::npos);
}

TEST(SweepSpec, DevicesAndDuplicateKeysAreRefused) {
  EXPECT_THROW((void)load_sweep("/dev/zero"), InputError);  // read forever before issue #20
  const std::string dup = error_of(kBase + "seeds: [1]\nseeds: [2]\nparameters:\n  grid:\n    walk.sigma: [0.1]\n");
  EXPECT_NE(dup.find("duplicate key 'seeds'"), std::string::npos) << dup;
  EXPECT_NE(dup.find(":4:"), std::string::npos) << dup;
}

}  // namespace
}  // namespace vtb::experiment
