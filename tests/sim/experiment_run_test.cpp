// End-to-end: a tiny experiment with the real search run (2 trials x 2 conditions on a generated
// four-desk room, one apple): every run finishes, and a row of trials.csv is the metrics of the
// same run made directly with run_search (trial seed, condition).

#include <filesystem>

#include <gtest/gtest.h>

#include "coseek/sim/experiment.hpp"
#include "coseek/sim/scene_generator.hpp"
#include "datasets/test_dirs.hpp"

namespace coseek::sim {
namespace {

TEST(ExperimentRun, TinyExperimentWithTheRealRun) {
  const std::filesystem::path root = test::scratch_dir("experiment_run");
  GeneratorOptions g;
  g.seed = 3;
  g.desks = 4;
  Scene scene = generate_scene(g);
  scene.targets.count = 1;
  ExperimentOptions o;
  o.trials = 2;
  o.conditions = {robot::Condition::kNone, robot::Condition::kBidirectional};
  o.jobs = 2;
  o.plots = false;
  o.run.time_cap_s = 900.0;  // the default cap; bidirectional dialogue can take minutes
  const ExperimentReport report = run_experiment(scene, o, root / "e");
  EXPECT_EQ(report.runs, 4u);
  const TrialTable t = parse_trials_csv(test::file_bytes(root / "e" / "trials.csv"), "trials.csv");
  ASSERT_EQ(t.rows.size(), 4u);
  const auto col = [&](const char* name) {
    return static_cast<std::size_t>(std::find(t.metrics.begin(), t.metrics.end(), name) -
                                    t.metrics.begin());
  };
  for (const TrialRow& row : t.rows) {
    EXPECT_EQ(row.values[col("completed")], 1.0) << "trial " << row.trial;
    EXPECT_EQ(row.values[col("targets")], 1.0);
    EXPECT_GT(row.values[col("total_distance_m")], 0.0);
  }
  RunOptions direct = o.run;
  direct.seed = trial_seed(o.seed, 1);
  direct.condition = robot::Condition::kBidirectional;
  const RunMetrics m = run_search(scene, direct).metrics;
  const TrialRow& row = t.rows[3];
  ASSERT_EQ(row.trial, 1);
  ASSERT_EQ(row.condition, robot::Condition::kBidirectional);
  for (std::size_t i = 0; i < t.metrics.size(); ++i) {
    EXPECT_EQ(row.values[i], metric_value(m, t.metrics[i])) << t.metrics[i];
  }
}

}  // namespace
}  // namespace coseek::sim
