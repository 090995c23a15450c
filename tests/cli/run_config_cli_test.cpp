// The run options on the command line: a value out of its range exits 2 naming the key (run,
// experiment, bench run; --set and --config), a run's config.yaml repeats the run exactly, and
// the reasoning options set there reach the robot's decisions (events.jsonl).

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "datasets/test_dirs.hpp"
#include "support/run_coseek.hpp"

namespace {

namespace fs = std::filesystem;
using coseek::test::CliRun;
using coseek::test::file_bytes;
using coseek::test::run_coseek;
using coseek::test::scratch_dir;
using nlohmann::json;

void expect_refused(const std::string& args, const std::string& message, const fs::path& out) {
  const CliRun r = run_coseek(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
  EXPECT_NE(r.output.find(message), std::string::npos) << args << "\n" << r.output;
  EXPECT_FALSE(fs::exists(out)) << args;
}

std::vector<json> events_of(const fs::path& dir, const std::string& type) {
  std::vector<json> out;
  std::istringstream lines(file_bytes(dir / "events.jsonl"));
  for (std::string line; std::getline(lines, line);) {
    json e = json::parse(line);
    if (e["type"] == type) out.push_back(std::move(e));
  }
  return out;
}

const std::string kRun = "-q run --scene office --condition bidirectional --seed 1";

TEST(RunConfigCli, ValuesOutOfRangeExitTwoNamingTheKey) {
  const fs::path root = scratch_dir("run_config_cli_bad");
  const fs::path out = root / "out";
  const std::string o = " --out " + out.string();
  expect_refused(kRun + " --set robot.speed_mps=-1" + o,
                 "--set robot.speed_mps=-1: robot.speed_mps must be > 0, got -1", out);
  expect_refused(kRun + " --set person.answer_error_rate=1.5" + o,
                 "person.answer_error_rate must be in [0, 1], got 1.5", out);
  expect_refused(kRun + " --set robot.question_policy=cost_aware" + o,
                 "robot.question_policy must be one of never, thesis, got 'cost_aware'", out);
  expect_refused("-q experiment --trials 2 --set robot.laser_rate_hz=0" + o,
                 "robot.laser_rate_hz must be > 0, got 0", out);
  expect_refused("-q experiment --trials 2 --set estimation.desk_match_fraction=1.2" + o,
                 "estimation.desk_match_fraction must be in (0, 1], got 1.2", out);
  const CliRun bench = run_coseek("bench run --seeds 1 --set prediction.horizon_s=0");
  EXPECT_EQ(bench.exit_code, 2) << bench.output;
  EXPECT_NE(bench.output.find("prediction.horizon_s must be > 0, got 0"), std::string::npos)
      << bench.output;
  const fs::path file = root / "bad.yaml";
  coseek::test::put_file(file, "travel:\n  walking_speed_mps: -1\n");
  expect_refused(kRun + " --config " + file.string() + o,
                 file.string() + ":2:22: travel.walking_speed_mps must be > 0, got -1", out);
}

// `coseek run --config DIR/config.yaml` with the run's condition and seed is the same run, with
// reasoning options changed from their defaults.
TEST(RunConfigCli, ConfigYamlRepeatsTheRun) {
  const fs::path root = scratch_dir("run_config_cli_repeat");
  const std::string sets =
      " --set run.time_cap_s=120 --set questions.deviation_gap_threshold_s=7.5"
      " --set prediction.branch_window_s=1.5 --set planning.travel_decay_per_s=0.05";
  const CliRun first = run_coseek(kRun + sets + " --out " + (root / "first").string());
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const CliRun again = run_coseek(kRun + " --config " + (root / "first" / "config.yaml").string() +
                                  " --out " + (root / "again").string());
  ASSERT_EQ(again.exit_code, 0) << again.output;
  const std::string config = file_bytes(root / "first" / "config.yaml");
  EXPECT_NE(config.find("deviation_gap_threshold_s: 7.5\n"), std::string::npos) << config;
  EXPECT_NE(config.find("travel_decay_per_s: 0.05\n"), std::string::npos) << config;
  for (const char* f : {"config.yaml", "metrics.json", "events.jsonl", "trajectories.csv"}) {
    EXPECT_EQ(file_bytes(root / "first" / f), file_bytes(root / "again" / f)) << f;
  }
}

// The thresholds set on the command line are the ones the robot's decisions report: the
// estimation's desk-match tolerance is desk_match_fraction x the elapsed time (thesis 3.3.1), the
// prediction's branch window is branch_window_s (3.3.2) and the question's gap threshold is
// deviation_gap_threshold_s (4.1.2), whose comparison picks the question.
TEST(RunConfigCli, ReasoningThresholdsReachTheRobot) {
  const fs::path out = scratch_dir("run_config_cli_reach") / "run";
  // Seed 5: a run whose estimations ask (seed 1 of kRun has no estimation question).
  const CliRun r = run_coseek(
      "-q run --scene office --condition bidirectional --seed 5"
      " --set estimation.desk_match_fraction=0.1"
      " --set prediction.branch_window_s=1.5"
      " --set questions.deviation_gap_threshold_s=0.5 --out " +
      out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<json> estimations = events_of(out, "estimation");
  ASSERT_FALSE(estimations.empty());
  int questions = 0;
  for (const json& e : estimations) {
    EXPECT_NEAR(e["reason"]["threshold"].get<double>(), 0.1 * e["elapsed_s"].get<double>(), 1e-9);
    if (!e.contains("question_decision")) continue;
    const json& q = e["question_decision"];
    if (!q.contains("threshold")) continue;
    ++questions;
    EXPECT_EQ(q["threshold"].get<double>(), 0.5);
    EXPECT_EQ(q["rule"], q["value"].get<double>() > 0.5 ? "open-question" : "confirm-best");
  }
  EXPECT_GT(questions, 0);
  int branched = 0;
  for (const json& e : events_of(out, "prediction")) {
    const json& reason = e["reason"];
    if (reason["rule"] != "branch-within-window") continue;
    ++branched;
    EXPECT_EQ(reason["threshold"].get<double>(), 1.5);
    EXPECT_GT(reason["value"].get<double>(), 1.5);  // the first start left out is beyond it
  }
  EXPECT_GT(branched, 0);
}

// robot.question_policy=never: in the bidirectional condition the robot still estimates, but
// never asks (the default policy asks in this run).
TEST(RunConfigCli, QuestionPolicyReachesTheRobot) {
  const fs::path root = scratch_dir("run_config_cli_policy");
  ASSERT_EQ(run_coseek(kRun + " --out " + (root / "thesis").string()).exit_code, 0);
  const CliRun r =
      run_coseek(kRun + " --set robot.question_policy=never --out " + (root / "never").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json thesis = json::parse(file_bytes(root / "thesis" / "metrics.json"));
  const json never = json::parse(file_bytes(root / "never" / "metrics.json"));
  EXPECT_GT(thesis["questions_robot_to_human"].get<int>(), 0);
  EXPECT_EQ(never["questions_robot_to_human"].get<int>(), 0);
  int decided = 0;
  for (const json& e : events_of(root / "never", "estimation")) {
    if (!e.contains("question_decision")) continue;
    ++decided;
    EXPECT_EQ(e["question_decision"]["rule"], "policy-never-asks");
  }
  EXPECT_GT(decided, 0);
}

}  // namespace
