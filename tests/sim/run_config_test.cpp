#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <yaml-cpp/yaml.h>

#include "../datasets/test_dirs.hpp"
#include "coseek/core/error.hpp"
#include "coseek/core/event_log.hpp"
#include "coseek/robot/conditions.hpp"
#include "coseek/sim/search_run.hpp"

namespace sim = coseek::sim;
namespace robot = coseek::robot;
using coseek::EventLog;
namespace fs = std::filesystem;

namespace {

std::string error_of(const fs::path& path, const std::vector<std::string>& sets = {}) {
  try {
    (void)sim::load_run_options(path, sets);
  } catch (const coseek::Error& e) {
    return e.what();
  }
  return "";
}

fs::path write_config(const std::string& name, const std::string& text) {
  const fs::path dir = coseek::test::scratch_dir("run_config_" + name);
  const fs::path file = dir / "config.yaml";
  coseek::test::put_file(file, text);
  return file;
}

}  // namespace

// The shipped config documents the defaults: reading it gives exactly the in-class defaults.
TEST(RunConfig, ShippedDefaultsEqualInClassDefaults) {
  const fs::path shipped = fs::path(COSEEK_SOURCE_DIR) / "config" / "default.yaml";
  const sim::RunOptions read = sim::load_run_options(shipped);
  EXPECT_EQ(sim::run_options_to_yaml(read), sim::run_options_to_yaml(sim::RunOptions{}));
}

TEST(RunConfig, YamlRoundTripsAndOverridesApply) {
  sim::RunOptions o;
  o.person.speed_mps = 1.25;
  o.robot.depth_stride = 3;
  o.time_cap_s = 120.0;
  const fs::path file = write_config("roundtrip", sim::run_options_to_yaml(o));
  const sim::RunOptions back = sim::load_run_options(file);
  EXPECT_EQ(back.person.speed_mps, 1.25);
  EXPECT_EQ(back.robot.depth_stride, 3);
  EXPECT_EQ(back.time_cap_s, 120.0);
  EXPECT_EQ(sim::run_options_to_yaml(back), sim::run_options_to_yaml(o));

  const sim::RunOptions set =
      sim::load_run_options(file, {"person.speed_mps=0.8", "dialogue.sigma_log=0.5"});
  EXPECT_EQ(set.person.speed_mps, 0.8);
  EXPECT_EQ(set.dialogue.sigma_log, 0.5);
  EXPECT_EQ(set.robot.depth_stride, 3);  // from the file
}

TEST(RunConfig, BadFilesNameFileLineAndColumn) {
  const fs::path unknown_key = write_config("unknown_key", "run:\n  dt_s: 0.1\n  bogus: 3\n");
  EXPECT_EQ(error_of(unknown_key),
            unknown_key.string() + ":3:3: unknown key 'bogus' in section 'run'");
  const fs::path bad_value = write_config("bad_value", "person:\n  speed_mps: fast\n");
  EXPECT_EQ(error_of(bad_value),
            bad_value.string() + ":2:14: person.speed_mps must be a finite number, got 'fast'");
  const fs::path bad_section = write_config("bad_section", "people:\n  speed_mps: 1\n");
  EXPECT_NE(error_of(bad_section).find(":1:1: unknown section 'people'"), std::string::npos);
  const fs::path syntax = write_config("syntax", "run: [1, 2\n");
  EXPECT_EQ(error_of(syntax).rfind(syntax.string() + ":", 0), 0u);
  EXPECT_EQ(error_of("/nonexistent/coseek.yaml"),
            "/nonexistent/coseek.yaml: cannot open the config file");
}

TEST(RunConfig, BadOverridesAreNamed) {
  EXPECT_EQ(error_of("", {"speed=1"}), "--set speed=1: expected section.key=value");
  EXPECT_EQ(error_of("", {"robot.nope=1"}),
            "--set robot.nope=1: unknown key 'nope' in section 'robot'");
  EXPECT_EQ(error_of("", {"robot.depth_stride=1.5"}),
            "--set robot.depth_stride=1.5: robot.depth_stride must be an integer, got '1.5'");
}

// Every option of every section: its key in the shipped config, and for a number a valid range.
TEST(RunConfig, EveryNumericOptionHasARange) {
  const std::vector<sim::RunOptionInfo> options = sim::describe_run_options();
  const YAML::Node shipped =
      YAML::LoadFile((fs::path(COSEEK_SOURCE_DIR) / "config" / "default.yaml").string());
  std::set<std::string> keys;
  for (const sim::RunOptionInfo& o : options) {
    EXPECT_TRUE(keys.insert(o.key).second) << o.key << " twice";
    if (o.type == "a finite number" || o.type == "an integer") {
      EXPECT_FALSE(o.valid.empty()) << o.key << " has no range in sim/src/run_config.cpp";
    }
    const std::size_t dot = o.key.find('.');
    const std::string section = o.key.substr(0, dot), key = o.key.substr(dot + 1);
    EXPECT_TRUE(shipped[section] && shipped[section][key]) << o.key << " not in default.yaml";
  }
  for (const char* key : {"estimation.desk_match_fraction", "prediction.horizon_s",
                          "travel.same_frontier_min_stay_s", "questions.deviation_gap_threshold_s",
                          "answers.pointing_margin_rad", "planning.travel_decay_per_s"}) {
    EXPECT_EQ(keys.count(key), 1u) << key;
  }
}

// docs/experiments_cli.md lists every option with its range: a row "| `section.key` | range |".
TEST(RunConfig, DocsListEveryOptionAndItsRange) {
  std::ifstream in(fs::path(COSEEK_SOURCE_DIR) / "docs" / "experiments_cli.md");
  std::stringstream text;
  text << in.rdbuf();
  const std::string doc = text.str();
  for (const sim::RunOptionInfo& o : sim::describe_run_options()) {
    const std::size_t row = doc.find("| `" + o.key + "` |");
    ASSERT_NE(row, std::string::npos) << o.key << " not in docs/experiments_cli.md";
    const std::string line = doc.substr(row, doc.find('\n', row) - row);
    const std::string valid = o.valid.empty() ? o.type : o.valid;
    EXPECT_NE(line.find("| " + valid + " |"), std::string::npos) << line << "\nexpected " << valid;
  }
}

TEST(RunConfig, ReasoningOptionsRoundTrip) {
  sim::RunOptions o;
  o.robot.question_policy = "never";
  o.robot.estimation.desk_match_fraction = 0.15;
  o.robot.estimation.max_nodes = 1234;
  o.robot.prediction.branch_window_s = 1.5;
  o.robot.travel.fmm_order = 2;
  o.robot.questions.open_question_when = coseek::reasoning::OpenQuestionWhen::kDifferenceAtOrBelow;
  o.robot.answers.pointing.margin_rad = 0.25;
  o.robot.answers.clusters.max_desks = 2;
  o.robot.planning.leave_predicted_desks = false;
  const std::string yaml = sim::run_options_to_yaml(o);
  EXPECT_NE(yaml.find("question_policy: never\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("open_question_when: difference-at-or-below\n"), std::string::npos);
  const sim::RunOptions back = sim::load_run_options(write_config("reasoning_roundtrip", yaml));
  EXPECT_EQ(back.robot.question_policy, "never");
  EXPECT_EQ(back.robot.estimation.desk_match_fraction, 0.15);
  EXPECT_EQ(back.robot.estimation.max_nodes, 1234u);
  EXPECT_EQ(back.robot.prediction.branch_window_s, 1.5);
  EXPECT_EQ(back.robot.travel.fmm_order, 2);
  EXPECT_EQ(back.robot.questions.open_question_when,
            coseek::reasoning::OpenQuestionWhen::kDifferenceAtOrBelow);
  EXPECT_EQ(back.robot.answers.pointing.margin_rad, 0.25);
  EXPECT_EQ(back.robot.answers.clusters.max_desks, 2);
  EXPECT_FALSE(back.robot.planning.leave_predicted_desks);
  EXPECT_EQ(sim::run_options_to_yaml(back), yaml);
  // The robot's estimation bound is its own default, not the library's.
  EXPECT_EQ(sim::RunOptions{}.robot.estimation.max_nodes, 20000u);
  EXPECT_EQ(coseek::reasoning::RouteEstimationOptions{}.max_nodes, 200000u);
}

// Each kind of check: open and closed bounds, fractions, counts (never wrapped), names, pairs.
TEST(RunConfig, ValuesOutOfRangeAreRefusedNamingTheKey) {
  EXPECT_EQ(error_of("", {"robot.speed_mps=-1"}),
            "--set robot.speed_mps=-1: robot.speed_mps must be > 0, got -1");
  EXPECT_EQ(error_of("", {"robot.laser_rate_hz=0"}),
            "--set robot.laser_rate_hz=0: robot.laser_rate_hz must be > 0, got 0");
  EXPECT_EQ(error_of("", {"person.answer_error_rate=1.5"}),
            "--set person.answer_error_rate=1.5: person.answer_error_rate must be in [0, 1], got "
            "1.5");
  EXPECT_EQ(error_of("", {"estimation.desk_match_fraction=0"}),
            "--set estimation.desk_match_fraction=0: estimation.desk_match_fraction must be in "
            "(0, 1], got 0");
  EXPECT_EQ(error_of("", {"dialogue.sigma_log=-0.1"}),
            "--set dialogue.sigma_log=-0.1: dialogue.sigma_log must be >= 0, got -0.1");
  EXPECT_EQ(error_of("", {"estimation.max_nodes=-1"}),
            "--set estimation.max_nodes=-1: estimation.max_nodes must be >= 1, got -1");
  EXPECT_EQ(error_of("", {"travel.fmm_order=3"}),
            "--set travel.fmm_order=3: travel.fmm_order must be in [1, 2], got 3");
  EXPECT_EQ(error_of("", {"robot.question_policy=cost_aware"}),
            "--set robot.question_policy=cost_aware: robot.question_policy must be one of never, "
            "thesis, got 'cost_aware'");
  EXPECT_EQ(error_of("", {"questions.open_question_when=sometimes"}),
            "--set questions.open_question_when=sometimes: questions.open_question_when must be "
            "one of difference-above, difference-at-or-below, got 'sometimes'");
  EXPECT_EQ(error_of("", {"planning.leave_predicted_desks=yes"}),
            "--set planning.leave_predicted_desks=yes: planning.leave_predicted_desks must be true "
            "or false, got 'yes'");
  EXPECT_EQ(error_of("", {"planning.min_desk_distance_m=2.5"}),
            "--set planning.min_desk_distance_m=2.5: planning.min_desk_distance_m (2.5) must be "
            "below planning.max_desk_distance_m (2)");
  // The bounds themselves: closed ends are valid, and a valid value is stored.
  const sim::RunOptions edge = sim::load_run_options(
      "", {"robot.searched_fraction=1", "person.answer_error_rate=0", "travel.fmm_order=2",
           "robot.radius_m=0", "robot.question_policy=never"});
  EXPECT_EQ(edge.robot.searched_fraction, 1.0);
  EXPECT_EQ(edge.person.answer_error_rate, 0.0);
  EXPECT_EQ(edge.robot.travel.fmm_order, 2);
  EXPECT_EQ(edge.robot.radius_m, 0.0);
  EXPECT_EQ(edge.robot.question_policy, "never");
  // A pair fixed by a later override is valid: the order is checked once everything is in.
  EXPECT_NO_THROW((void)sim::load_run_options(
      "", {"planning.min_desk_distance_m=2.5", "planning.max_desk_distance_m=3"}));
}

TEST(RunConfig, FileValuesOutOfRangeNameFileLineAndColumn) {
  const fs::path rate =
      write_config("zero_rate", "robot:\n  speed_mps: 0.3\n  camera_rate_hz: 0\n");
  EXPECT_EQ(error_of(rate), rate.string() + ":3:19: robot.camera_rate_hz must be > 0, got 0");
  const fs::path policy = write_config("policy", "robot:\n  question_policy: sometimes\n");
  EXPECT_EQ(error_of(policy), policy.string() +
                                  ":2:20: robot.question_policy must be one of never, thesis, got "
                                  "'sometimes'");
  const fs::path pair = write_config("pair", "robot:\n  obstacle_max_z_m: 0.2\n");
  EXPECT_EQ(error_of(pair), pair.string() +
                                ":2:21: robot.obstacle_min_z_m (0.35) must be below "
                                "robot.obstacle_max_z_m (0.2)");
  // An override after the file: the override is named.
  EXPECT_EQ(error_of(pair, {"robot.obstacle_max_z_m=0.3"}),
            "--set robot.obstacle_max_z_m=0.3: robot.obstacle_min_z_m (0.35) must be below "
            "robot.obstacle_max_z_m (0.3)");
}

// Options built in code get the same checks, naming the key.
TEST(RunConfig, ValidateNamesTheFirstBadKey) {
  sim::RunOptions o;
  EXPECT_NO_THROW(sim::validate_run_options(o));
  o.robot.prediction.horizon_s = 0.0;
  try {
    sim::validate_run_options(o);
    FAIL() << "no error";
  } catch (const coseek::Error& e) {
    EXPECT_STREQ(e.what(), "prediction.horizon_s must be > 0, got 0");
  }
  o = {};
  o.robot.question_policy = "cost_aware";
  EXPECT_THROW(sim::validate_run_options(o), coseek::Error);
}

// The robot keeps the reasoning options it was given and refuses a policy it does not know.
TEST(RunConfig, RobotTakesItsReasoningOptions) {
  const sim::RunOptions o =
      sim::load_run_options("", {"estimation.desk_match_fraction=0.1",
                                 "answers.cluster_max_desks=2", "robot.question_policy=never"});
  const robot::RobotAgent agent({1.0, 1.0, 0.0}, robot::Condition::kBidirectional, o.robot, 1,
                                nullptr);
  EXPECT_EQ(agent.options().estimation.desk_match_fraction, 0.1);
  EXPECT_EQ(agent.options().answers.clusters.max_desks, 2);
  EXPECT_EQ(agent.options().question_policy, "never");
  robot::RobotOptions bad = o.robot;
  bad.question_policy = "cost_aware";
  try {
    (void)robot::RobotAgent({1.0, 1.0, 0.0}, robot::Condition::kBidirectional, bad, 1, nullptr);
    FAIL() << "no error";
  } catch (const coseek::Error& e) {
    EXPECT_STREQ(e.what(), "robot: unknown question_policy 'cost_aware' (known: never, thesis)");
  }
}

TEST(Conditions, NamesRoundTrip) {
  for (const robot::Condition c : robot::all_conditions()) {
    EXPECT_EQ(robot::parse_condition(robot::to_string(c)), c);
  }
  EXPECT_FALSE(robot::parse_condition("both").has_value());
  EXPECT_TRUE(robot::robot_may_ask(robot::Condition::kBidirectional));
  EXPECT_FALSE(robot::robot_may_ask(robot::Condition::kHumanOnly));
  EXPECT_TRUE(robot::person_may_ask(robot::Condition::kHumanOnly));
  EXPECT_FALSE(robot::person_may_ask(robot::Condition::kOracle));
}

TEST(EventLog, LinesStartWithTimeAgentAndType) {
  EventLog log;
  log.add(1.5, "robot", "decision", R"({"action": "frontier", "id": 3})");
  log.add(2.0, "world", "run-end");
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log.lines()[0],
            R"({"t":1.5,"agent":"robot","type":"decision","action":"frontier","id":3})");
  EXPECT_EQ(log.text(),
            log.lines()[0] + "\n" + R"({"t":2.0,"agent":"world","type":"run-end"})" + "\n");
  EXPECT_THROW(log.add(3.0, "robot", "x", "[1, 2]"), std::invalid_argument);
}
