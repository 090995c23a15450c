// The experiment runner with a deterministic fake trial function (a function of the trial seed and
// the condition only): outputs identical at any job count, shards merged byte-identical to the
// unsharded run, merge refusing shards of other experiments, duplicates and gaps, summary.json's
// schema and numbers against the statistics recomputed from the fake's own values.

#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/sim/experiment.hpp"
#include "coseek/sim/statistics.hpp"
#include "datasets/test_dirs.hpp"

namespace coseek::sim {
namespace {

namespace fs = std::filesystem;
using test::file_bytes;
using test::scratch_dir;

// Mean effect of each condition on duplicates and distance (communication lowers both).
double condition_effect(robot::Condition c) {
  switch (c) {
    case robot::Condition::kNone:
      return 3.0;
    case robot::Condition::kRobotOnly:
      return 1.5;
    case robot::Condition::kHumanOnly:
      return 1.0;
    case robot::Condition::kBidirectional:
      return 1.2;
    case robot::Condition::kOracle:
      return 0.5;
  }
  return 0.0;
}

// The fake run: everything from the seed and the condition; a seed-dependent sleep so that runs
// finish out of order on several threads.
RunMetrics fake_trial(const Scene& scene, const RunOptions& o) {
  coseek::Rng rng(coseek::derive_seed(o.seed, "fake"));
  coseek::Rng per_condition(coseek::derive_seed(o.seed, to_string(o.condition)));
  std::this_thread::sleep_for(std::chrono::microseconds(o.seed % 1500));
  RunMetrics m;
  m.scene = scene.name;
  m.condition = o.condition;
  m.seed = o.seed;
  const double base = 100.0 + 60.0 * coseek::uniform01(rng);  // the trial's difficulty
  m.time_s = base + 10.0 * coseek::standard_normal(per_condition) +
             (o.condition == robot::Condition::kBidirectional ? 8.0 : 0.0);
  m.completed = m.time_s < 150.0;
  m.targets = 3;
  m.duplicate_searches = static_cast<int>(
      std::lround(condition_effect(o.condition) + coseek::uniform01(per_condition)));
  m.total_distance_m = 0.8 * base + 10.0 * condition_effect(o.condition) +
                       5.0 * coseek::standard_normal(per_condition);
  m.robot_distance_m = 0.4 * m.total_distance_m;
  m.human_distance_m = m.total_distance_m - m.robot_distance_m;
  m.questions_robot_to_human = robot_may_ask(o.condition) ? 2 : 0;
  m.questions_human_to_robot = person_may_ask(o.condition) ? 1 : 0;
  return m;
}

const Scene& office() {
  static const Scene scene = load_scene(resolve_scene("office"));
  return scene;
}

ExperimentOptions small_options(int trials) {
  ExperimentOptions o;
  o.trials = trials;
  o.seed = 7;
  o.plots = false;
  return o;
}

const char* kTables[] = {"experiment.json", "config.yaml", "trials.csv", "summary.json",
                         "summary.md"};

void expect_same_tables(const fs::path& a, const fs::path& b) {
  for (const char* f : kTables) {
    ASSERT_TRUE(fs::is_regular_file(a / f)) << a / f;
    ASSERT_TRUE(fs::is_regular_file(b / f)) << b / f;
    EXPECT_EQ(file_bytes(a / f), file_bytes(b / f)) << f;
  }
}

TEST(Experiment, ShardParsingAndPartition) {
  const Shard s = parse_shard("2/5");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 5);
  for (const char* bad : {"", "3", "0/2", "3/2", "a/b", "1/0", "-1/2", "1/2x", "/2"}) {
    EXPECT_THROW((void)parse_shard(bad), Error) << bad;
  }
  // Every trial in exactly one shard.
  std::multiset<int> seen;
  for (int k = 1; k <= 4; ++k) {
    for (int i : shard_trials(10, {k, 4})) {
      EXPECT_EQ(i % 4, k - 1);
      seen.insert(i);
    }
  }
  ASSERT_EQ(seen.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(seen.count(i), 1u);
}

TEST(Experiment, PairedSeedsAndJobsInvariance) {
  const fs::path root = scratch_dir("experiment_jobs");
  ExperimentOptions o = small_options(6);
  o.jobs = 1;
  std::size_t last_done = 0, calls = 0;
  const auto progress = [&](std::size_t done, std::size_t total) {
    EXPECT_EQ(total, 30u);
    EXPECT_GE(done, last_done);
    last_done = done;
    ++calls;
  };
  const ExperimentReport r1 = run_experiment(office(), o, root / "j1", fake_trial, progress);
  EXPECT_EQ(r1.runs, 30u);
  EXPECT_EQ(last_done, 30u);
  EXPECT_EQ(calls, 31u);  // (0, total), then one per run
  o.jobs = 2;
  (void)run_experiment(office(), o, root / "j2", fake_trial);
  o.jobs = 5;
  (void)run_experiment(office(), o, root / "j5", fake_trial);
  expect_same_tables(root / "j1", root / "j2");
  expect_same_tables(root / "j1", root / "j5");

  // Rows: by trial then condition; the trial seed is the same in every condition, and the values
  // are the fake's for that seed and condition.
  const TrialTable t = parse_trials_csv(file_bytes(root / "j1" / "trials.csv"), "trials.csv");
  ASSERT_EQ(t.rows.size(), 30u);
  EXPECT_EQ(t.metrics, experiment_metric_names());
  const std::vector<robot::Condition> conditions = robot::all_conditions();
  std::set<std::uint64_t> seeds;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    const TrialRow& row = t.rows[k];
    EXPECT_EQ(row.trial, static_cast<int>(k / 5));
    EXPECT_EQ(row.condition, conditions[k % 5]);
    EXPECT_EQ(row.seed, trial_seed(7, row.trial));
    seeds.insert(row.seed);
    RunOptions ro;
    ro.seed = row.seed;
    ro.condition = row.condition;
    const RunMetrics expected = fake_trial(office(), ro);
    for (std::size_t m = 0; m < t.metrics.size(); ++m) {
      EXPECT_EQ(row.values[m], metric_value(expected, t.metrics[m])) << t.metrics[m];
    }
  }
  EXPECT_EQ(seeds.size(), 6u);
}

TEST(Experiment, ShardsMergedEqualUnsharded) {
  const fs::path root = scratch_dir("experiment_shards");
  ExperimentOptions o = small_options(7);
  o.conditions = {robot::Condition::kNone, robot::Condition::kRobotOnly,
                  robot::Condition::kBidirectional};
  o.jobs = 2;
  (void)run_experiment(office(), o, root / "full", fake_trial);
  std::vector<fs::path> shards;
  for (int k = 1; k <= 3; ++k) {
    o.shard = {k, 3};
    o.jobs = k;  // any job count
    const fs::path dir = root / ("shard" + std::to_string(k));
    (void)run_experiment(office(), o, dir, fake_trial);
    EXPECT_TRUE(fs::is_regular_file(dir / "trials.csv"));
    EXPECT_FALSE(fs::exists(dir / "summary.json"));  // a shard alone is no experiment
    shards.push_back(dir);
  }
  // Shards in any order.
  (void)merge_experiments({shards[2], shards[0], shards[1]}, root / "merged", {false, {}, {}});
  expect_same_tables(root / "full", root / "merged");
}

TEST(Experiment, MergeRefusesOtherExperimentsDuplicatesAndGaps) {
  const fs::path root = scratch_dir("experiment_merge_refuses");
  ExperimentOptions o = small_options(4);
  o.conditions = {robot::Condition::kNone, robot::Condition::kHumanOnly};
  o.shard = {1, 2};
  (void)run_experiment(office(), o, root / "a1", fake_trial);
  o.shard = {2, 2};
  (void)run_experiment(office(), o, root / "a2", fake_trial);
  ExperimentOptions other_seed = o;
  other_seed.seed = 8;
  (void)run_experiment(office(), other_seed, root / "seed8", fake_trial);
  ExperimentOptions other_options = o;
  other_options.run.person.speed_mps = 1.2;
  (void)run_experiment(office(), other_options, root / "faster", fake_trial);
  ExperimentOptions other_conditions = o;
  other_conditions.conditions = {robot::Condition::kNone, robot::Condition::kRobotOnly};
  (void)run_experiment(office(), other_conditions, root / "robot", fake_trial);

  const MergeOptions no_plots{false, {}, {}};
  const auto refuses = [&](const std::vector<fs::path>& dirs, const std::string& needle) {
    const fs::path out = root / "out";
    try {
      (void)merge_experiments(dirs, out, no_plots);
      ADD_FAILURE() << "merge accepted: " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(out)) << "no output after a refused merge";
  };
  refuses({root / "a1", root / "seed8"}, "seed");
  refuses({root / "a1", root / "faster"}, "options_hash");
  refuses({root / "a1", root / "robot"}, "conditions");
  refuses({root / "a1", root / "a1"}, "in both");
  refuses({root / "a1"}, "missing");
  refuses({root / "a1", root / "nowhere"}, "no such experiment directory");
  fs::create_directories(root / "empty");
  refuses({root / "a1", root / "empty"}, "experiment.json");

  // A damaged trials.csv: named with line and column.
  fs::copy(root / "a2", root / "damaged", fs::copy_options::recursive);
  std::string csv = file_bytes(root / "damaged" / "trials.csv");
  const std::size_t second_line = csv.find('\n') + 1;
  const std::size_t third_field = csv.find(',', csv.find(',', second_line) + 1) + 1;
  csv.replace(third_field, csv.find(',', third_field) - third_field, "sideways");
  test::put_file(root / "damaged" / "trials.csv", csv);
  refuses({root / "a1", root / "damaged"}, "trials.csv:2:");
  // Hand-edited options: config.yaml no longer matches the recorded hash.
  fs::copy(root / "a2", root / "edited", fs::copy_options::recursive);
  test::put_file(root / "edited" / "config.yaml",
                 file_bytes(root / "a2" / "config.yaml") + "# edited\n");
  refuses({root / "a1", root / "edited"}, "config.yaml: does not match");

  // The good pair merges.
  (void)merge_experiments({root / "a1", root / "a2"}, root / "good", no_plots);
  EXPECT_TRUE(fs::is_regular_file(root / "good" / "summary.json"));
}

TEST(Experiment, SummaryJsonSchemaAndNumbers) {
  const fs::path root = scratch_dir("experiment_summary");
  ExperimentOptions o = small_options(12);
  o.jobs = 2;
  (void)run_experiment(office(), o, root / "e", fake_trial);
  const TrialTable t = parse_trials_csv(file_bytes(root / "e" / "trials.csv"), "trials.csv");
  const nlohmann::ordered_json j =
      nlohmann::ordered_json::parse(file_bytes(root / "e" / "summary.json"));

  ASSERT_TRUE(j.contains("conditions"));
  ASSERT_TRUE(j.contains("tests"));
  std::vector<std::string> names;
  for (const auto& [name, _] : j["conditions"].items()) names.push_back(name);
  EXPECT_EQ(names, (std::vector<std::string>{"none", "robot_only", "human_only", "bidirectional",
                                             "oracle"}));
  const auto values = [&](robot::Condition c, const std::string& metric) {
    std::vector<double> v;
    const std::size_t m = static_cast<std::size_t>(
        std::find(t.metrics.begin(), t.metrics.end(), metric) - t.metrics.begin());
    for (const TrialRow& r : t.rows) {
      if (r.condition == c) v.push_back(r.values[m]);
    }
    return v;
  };
  for (const robot::Condition c : robot::all_conditions()) {
    const auto& per_metric = j["conditions"][to_string(c)];
    for (const std::string& metric : experiment_metric_names()) {
      ASSERT_TRUE(per_metric.contains(metric)) << metric;
      const auto& e = per_metric[metric];
      const SampleSummary s = summarize(values(c, metric));
      EXPECT_EQ(e["n"].get<int>(), 12);
      EXPECT_DOUBLE_EQ(e["mean"].get<double>(), s.mean) << metric;
      if (s.sd > 0.0) {
        EXPECT_DOUBLE_EQ(e["sd"].get<double>(), s.sd) << metric;
        ASSERT_EQ(e["ci95"].size(), 2u);
        EXPECT_LT(e["ci95"][0].get<double>(), s.mean);
        EXPECT_GT(e["ci95"][1].get<double>(), s.mean);
      }
    }
  }
  const auto& tests = j["tests"];
  EXPECT_EQ(tests["reference"], "none");
  for (const char* kind : {"unpaired", "welch", "paired"}) {
    ASSERT_TRUE(tests.contains(kind)) << kind;
    EXPECT_FALSE(tests[kind].contains("none"));
    for (const char* c : {"robot_only", "human_only", "bidirectional", "oracle"}) {
      for (const char* metric : {"time_s", "duplicate_searches", "total_distance_m"}) {
        const auto& r = tests[kind][c][metric];
        for (const char* key : {"df", "t", "p_one_sided", "p_two_sided", "mark"}) {
          EXPECT_TRUE(r.contains(key)) << kind << " " << c << " " << metric << " " << key;
        }
        const std::string mark = r["mark"];
        EXPECT_TRUE(mark == "**" || mark == "*" || mark == "ns") << mark;
      }
    }
  }
  // The thesis's tests: pooled, df = n1 + n2 - 2; paired df = n - 1; numbers recomputed.
  const auto& u = tests["unpaired"]["human_only"]["total_distance_m"];
  const TTestResult ref = unpaired_t_test(values(robot::Condition::kNone, "total_distance_m"),
                                          values(robot::Condition::kHumanOnly, "total_distance_m"));
  EXPECT_EQ(u["df"].get<double>(), 22.0);
  EXPECT_DOUBLE_EQ(u["t"].get<double>(), ref.t);
  EXPECT_DOUBLE_EQ(u["p_one_sided"].get<double>(), ref.p_one_sided);
  // The fake's conditions lower the distance by 20 m against a 5 m noise: clearly significant.
  EXPECT_GT(ref.t, 0.0);
  EXPECT_EQ(u["mark"], "**");
  const auto& p = tests["paired"]["human_only"]["total_distance_m"];
  EXPECT_EQ(p["df"].get<double>(), 11.0);
  const TTestResult pref = paired_t_test(values(robot::Condition::kNone, "total_distance_m"),
                                         values(robot::Condition::kHumanOnly, "total_distance_m"));
  EXPECT_DOUBLE_EQ(p["t"].get<double>(), pref.t);
  // Pairing removes the trial's difficulty (0.8 * base, base spread 60 s): a larger t.
  EXPECT_GT(pref.t, ref.t);

  const std::string md = file_bytes(root / "e" / "summary.md");
  for (const char* needle :
       {"Table 5.1", "156.33", "126.33", "Degrees of freedom", "Paired", "Robot-only", "Oracle",
        "box_time_s.png", "The robot's searches: chosen and incidental"}) {
    EXPECT_NE(md.find(needle), std::string::npos) << needle;
  }
}

TEST(Experiment, FailedRunLeavesNoOutput) {
  const fs::path root = scratch_dir("experiment_failure");
  ExperimentOptions o = small_options(5);
  o.jobs = 2;
  const std::uint64_t bad_seed = trial_seed(o.seed, 3);
  const auto failing = [&](const Scene& s, const RunOptions& ro) {
    if (ro.seed == bad_seed && ro.condition == robot::Condition::kHumanOnly) {
      throw std::runtime_error("run 3 failed");
    }
    return fake_trial(s, ro);
  };
  EXPECT_THROW((void)run_experiment(office(), o, root / "out", failing), std::runtime_error);
  EXPECT_FALSE(fs::exists(root / "out"));
  o.conditions = {robot::Condition::kNone, robot::Condition::kNone};
  EXPECT_THROW((void)run_experiment(office(), o, root / "out", fake_trial), Error);
  o.conditions = {robot::Condition::kNone};
  o.trials = 0;
  EXPECT_THROW((void)run_experiment(office(), o, root / "out", fake_trial), Error);
}

TEST(Experiment, CsvRoundTripAndErrors) {
  TrialTable t;
  t.metrics = {"time_s", "total_distance_m"};
  t.rows.push_back({0, 123, robot::Condition::kNone, {156.33, 0.1 + 0.2}});
  t.rows.push_back({1, 18446744073709551615ULL, robot::Condition::kOracle, {1e-300, 12345678.9}});
  const std::string csv = trials_to_csv(t);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "trial,seed,condition,time_s,total_distance_m");
  const TrialTable back = parse_trials_csv(csv, "t.csv");
  ASSERT_EQ(back.rows.size(), 2u);
  EXPECT_EQ(back.metrics, t.metrics);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.rows[i].trial, t.rows[i].trial);
    EXPECT_EQ(back.rows[i].seed, t.rows[i].seed);
    EXPECT_EQ(back.rows[i].condition, t.rows[i].condition);
    EXPECT_EQ(back.rows[i].values, t.rows[i].values);  // exact: shortest round-trip text
  }
  EXPECT_EQ(trials_to_csv(back), csv);
  const auto message = [](const std::string& text) {
    try {
      (void)parse_trials_csv(text, "t.csv");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("trial,seed,condition,time_s\n0,1,none,abc\n"),
            "t.csv:2:10: bad number 'abc' for time_s");
  EXPECT_EQ(message("trial,seed,condition,time_s\n0,1,sideways,3\n"),
            "t.csv:2:5: unknown condition 'sideways'");
  EXPECT_EQ(message("trial,seed,condition,time_s\n0,1,none\n"),
            "t.csv:2:1: expected 4 fields, found 3");
  EXPECT_EQ(message("seed,trial\n"), "t.csv:1:1: header must start with trial,seed,condition");
}

// The change against None, paired by trial, on a table worked by hand: None 10, 20, 30 and
// Robot-only 9, 17, 28 (trials listed out of order, and a trial only None ran, which is left out):
// differences -1, -3, -2, mean -2, sd 1, 95 % interval -2 -+ t(0.975, 2) / sqrt(3), where with
// two degrees of freedom Student's quantile has the closed form t(p) = (2p - 1) / sqrt(2p(1 - p))
// (4.303 in the tables); in percent of None's mean over the paired trials (20).
TEST(Experiment, ChangeAgainstNonePairedByTrial) {
  TrialTable t;
  t.metrics = {"time_s"};
  t.rows.push_back({2, 3, robot::Condition::kRobotOnly, {28.0}});
  t.rows.push_back({0, 1, robot::Condition::kNone, {10.0}});
  t.rows.push_back({1, 2, robot::Condition::kNone, {20.0}});
  t.rows.push_back({0, 1, robot::Condition::kRobotOnly, {9.0}});
  t.rows.push_back({2, 3, robot::Condition::kNone, {30.0}});
  t.rows.push_back({1, 2, robot::Condition::kRobotOnly, {17.0}});
  t.rows.push_back({3, 4, robot::Condition::kNone, {1000.0}});
  const nlohmann::json j = nlohmann::json::parse(
      summary_to_json(t, {robot::Condition::kNone, robot::Condition::kRobotOnly}));
  const nlohmann::json& c = j["change_vs_none"]["conditions"]["robot_only"]["time_s"];
  const double p = 0.975;
  const double half = (2.0 * p - 1.0) / std::sqrt(2.0 * p * (1.0 - p)) / std::sqrt(3.0);
  EXPECT_EQ(c["n"], 3);
  EXPECT_NEAR(c["mean_difference"].get<double>(), -2.0, 1e-12);
  EXPECT_NEAR(c["ci95"][0].get<double>(), -2.0 - half, 1e-9);
  EXPECT_NEAR(c["ci95"][1].get<double>(), -2.0 + half, 1e-9);
  EXPECT_NEAR(c["relative_percent"].get<double>(), -10.0, 1e-10);
  EXPECT_NEAR(c["relative_ci95_percent"][0].get<double>(), 100.0 * (-2.0 - half) / 20.0, 1e-8);
  // Thesis Table 5.1: (148.00 - 156.33) / 156.33.
  EXPECT_NEAR(c["thesis_relative_percent"].get<double>(), 100.0 * (148.0 - 156.33) / 156.33, 1e-9);
  const std::string md =
      summary_to_markdown(t, {robot::Condition::kNone, robot::Condition::kRobotOnly}, "hand");
  EXPECT_NE(md.find("| Robot-only | -10.0 % [-22.4, +2.4] | -5.3 % |"), std::string::npos) << md;
}

TEST(Experiment, OptionsHash) {
  RunOptions a;
  RunOptions b;
  EXPECT_EQ(options_hash(a), options_hash(b));
  EXPECT_EQ(options_hash(a).size(), 16u);
  // config.yaml of an experiment reads back to the same options, hence the same hash.
  EXPECT_EQ(options_hash(load_run_options({}, {"person.speed_mps=1.0"})), options_hash(a));
  EXPECT_NE(options_hash(load_run_options({}, {"person.speed_mps=1.1"})), options_hash(a));
  b.seed = 99;  // per run, not part of the experiment's options
  b.condition = robot::Condition::kOracle;
  EXPECT_EQ(options_hash(a), options_hash(b));
  b.robot.camera_rate_hz = 1.0;
  EXPECT_NE(options_hash(a), options_hash(b));
  b = a;
  b.dialogue.sigma_log = 0.4;
  EXPECT_NE(options_hash(a), options_hash(b));
  b = a;
  b.time_cap_s = 600.0;
  EXPECT_NE(options_hash(a), options_hash(b));
}

bool have_matplotlib() {
  return std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0;
}

TEST(Experiment, BoxPlots) {
  const fs::path root = scratch_dir("experiment_plots");
  ExperimentOptions o = small_options(5);
  o.conditions = {robot::Condition::kNone, robot::Condition::kRobotOnly,
                  robot::Condition::kHumanOnly, robot::Condition::kBidirectional};
  o.plots = true;
  o.plot_script = fs::path(COSEEK_SOURCE_DIR) / "scripts" / "plot_experiment.py";
  // No interpreter: a warning, the tables all the same.
  o.python = "/nonexistent/python3";
  const ExperimentReport missing = run_experiment(office(), o, root / "nopython", fake_trial);
  ASSERT_EQ(missing.warnings.size(), 1u);
  EXPECT_NE(missing.warnings[0].find("/nonexistent/python3"), std::string::npos);
  EXPECT_TRUE(fs::is_regular_file(root / "nopython" / "summary.json"));
  EXPECT_FALSE(fs::exists(root / "nopython" / "box_time_s.png"));
  if (!have_matplotlib()) GTEST_SKIP() << "python3-matplotlib is not installed";

  o.python = "/usr/bin/python3";
  const ExperimentReport full = run_experiment(office(), o, root / "full", fake_trial);
  EXPECT_TRUE(full.warnings.empty()) << full.warnings[0];
  for (const char* png :
       {"box_time_s.png", "box_duplicate_searches.png", "box_total_distance_m.png"}) {
    const std::string bytes = file_bytes(root / "full" / png);
    ASSERT_GT(bytes.size(), 1000u) << png;
    EXPECT_EQ(bytes.substr(1, 3), "PNG") << png;
  }
  // Merged shards draw the same pictures.
  o.shard = {1, 2};
  (void)run_experiment(office(), o, root / "s1", fake_trial);
  o.shard = {2, 2};
  (void)run_experiment(office(), o, root / "s2", fake_trial);
  MergeOptions m;
  m.plot_script = o.plot_script;
  (void)merge_experiments({root / "s1", root / "s2"}, root / "merged", m);
  for (const char* png :
       {"box_time_s.png", "box_duplicate_searches.png", "box_total_distance_m.png"}) {
    EXPECT_EQ(file_bytes(root / "full" / png), file_bytes(root / "merged" / png)) << png;
  }
}

}  // namespace
}  // namespace coseek::sim
