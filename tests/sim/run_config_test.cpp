#include <gtest/gtest.h>

#include <filesystem>
#include <string>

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
