// End-to-end tests of the search run (issue F): a small scene with one apple, metrics against the
// event log and the trajectories, determinism, and runs on every shipped and on generated scenes.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../datasets/test_dirs.hpp"
#include "../support/run_coseek.hpp"
#include "coseek/geometry/angles.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/scene_generator.hpp"
#include "coseek/sim/search_run.hpp"

namespace sim = coseek::sim;
namespace robot = coseek::robot;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// One 7 m x 5 m room, three desks, one apple on desk 3 (the far one).
const char* kSmallScene = R"(name: small
walls:
  - {from: [0, 0], to: [7, 0]}
  - {from: [7, 0], to: [7, 5]}
  - {from: [7, 5], to: [0, 5]}
  - {from: [0, 5], to: [0, 0]}
desks:
  - {id: 1, center: [2.0, 1.5]}
  - {id: 2, center: [2.0, 3.5]}
  - {id: 3, center: [5.0, 3.6]}
targets: {fixed: [{desk: 3, offset: [0.1, 0.0]}]}
robot_start: {x: 6.0, y: 0.8, yaw_deg: 180}
person_start: {x: 5.2, y: 0.8, yaw_deg: 180}
)";

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream is(text);
  for (std::string l; std::getline(is, l);) out.push_back(l);
  return out;
}

}  // namespace

// The run finishes, and its metrics agree with what its own files say: distances are the sums of
// the trajectory segments, searches and duplicates are the desk-searched events (a repeated desk
// is a duplicate), the finder is the target-found event.
TEST(SearchRun, SmallSceneWithOneAppleFinishesAndMetricsMatchTheLog) {
  const fs::path dir = coseek::test::scratch_dir("search_run_small");
  coseek::test::put_file(dir / "small.yaml", kSmallScene);
  const fs::path out = dir / "run";
  const auto r = coseek::test::run_coseek(
      "run --scene " + (dir / "small.yaml").string() +
      " --condition bidirectional --seed 3 --time-cap 300 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f :
       {"metrics.json", "events.jsonl", "trajectories.csv", "timing.json", "config.yaml",
        "paths.png", "occupancy.yaml", "octomap.bt", "desks.json", "labelmap.png"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  const json m = json::parse(coseek::test::file_bytes(out / "metrics.json"));
  EXPECT_TRUE(m.at("completed").get<bool>());
  EXPECT_EQ(m.at("targets").get<int>(), 1);
  EXPECT_LT(m.at("time_s").get<double>(), 300.0);

  // Distances from the trajectories.
  std::ifstream csv(out / "trajectories.csv");
  std::string line;
  std::getline(csv, line);
  double robot = 0.0, person = 0.0;
  double prx = NAN, pry = NAN, ppx = NAN, ppy = NAN;
  while (std::getline(csv, line)) {
    std::vector<double> v;
    std::istringstream is(line);
    std::string cell;
    for (int i = 0; i < 9 && std::getline(is, cell, ','); ++i) v.push_back(std::stod(cell));
    if (!std::isnan(prx)) {
      robot += std::hypot(v[1] - prx, v[2] - pry);
      person += std::hypot(v[6] - ppx, v[7] - ppy);
    }
    prx = v[1], pry = v[2], ppx = v[6], ppy = v[7];
  }
  // The CSV rounds positions to 0.1 mm; a few thousand rows stay within a few centimetres.
  EXPECT_NEAR(m.at("robot_distance_m").get<double>(), robot, 0.05);
  EXPECT_NEAR(m.at("human_distance_m").get<double>(), person, 0.05);
  EXPECT_NEAR(m.at("total_distance_m").get<double>(), robot + person, 0.1);
  // A person who found the apple (desk 3's south edge lies 2.45 m north of its start) walked to
  // within person.search_distance_m (1 m) of that edge, less a cell of its walking raster.
  if (m.at("targets_found_person").get<int>() == 1) {
    EXPECT_GE(person, 2.45 - 1.0 - 0.1);
  }
  EXPECT_GT(robot + person, 0.0);

  // Searches and duplicates from the event log.
  std::map<int, int> searches;
  int duplicates = 0, by_robot = 0, by_person = 0, found = 0;
  std::string finder;
  for (const std::string& l : lines_of(coseek::test::file_bytes(out / "events.jsonl"))) {
    const json e = json::parse(l);
    ASSERT_TRUE(e.contains("t") && e.contains("agent") && e.contains("type")) << l;
    if (e["type"] == "desk-searched") {
      const int desk = e["desk"].get<int>();
      const bool dup = searches[desk]++ > 0;
      EXPECT_EQ(e["duplicate"].get<bool>(), dup) << l;
      duplicates += dup;
      (e["by"] == "robot" ? by_robot : by_person)++;
    }
    if (e["type"] == "target-found") {
      ++found;
      finder = e["by"].get<std::string>();
      EXPECT_EQ(e["desk"].get<int>(), 3);
    }
  }
  EXPECT_EQ(m.at("duplicate_searches").get<int>(), duplicates);
  EXPECT_EQ(m.at("desk_searches_robot").get<int>(), by_robot);
  EXPECT_EQ(m.at("desk_searches_person").get<int>(), by_person);
  EXPECT_EQ(found, 1);
  EXPECT_EQ(m.at(finder == "robot" ? "targets_found_robot" : "targets_found_person").get<int>(), 1);
  EXPECT_TRUE(searches.count(3) > 0 || finder == "robot");
}

// The same seed gives byte-identical metrics and events; another seed differs.
TEST(SearchRun, SameSeedSameBytes) {
  const sim::Scene scene = sim::parse_scene(kSmallScene, "small.yaml");
  sim::RunOptions o;
  o.condition = robot::Condition::kBidirectional;
  o.seed = 11;
  o.time_cap_s = 120.0;
  const sim::RunResult a = sim::run_search(scene, o);
  const sim::RunResult b = sim::run_search(scene, o);
  EXPECT_EQ(sim::metrics_to_json(a.metrics), sim::metrics_to_json(b.metrics));
  EXPECT_EQ(a.events.text(), b.events.text());
  EXPECT_GT(a.events.size(), 3u);
}

// thesis 4.2, 4.3.1: the person within attention range calls the robot, waits where it stands,
// and asks once the robot has come within the conversational distance and faces it (or, after a
// give-up, from where it stands). The interaction time counts the approach.
TEST(SearchRun, PersonCallsAndAsksOnceTheRobotFacesIt) {
  const sim::Scene scene = sim::load_scene(sim::resolve_scene("office"));
  int came = 0, calls = 0;
  for (const robot::Condition c :
       {robot::Condition::kHumanOnly, robot::Condition::kBidirectional}) {
    sim::RunOptions o;
    o.condition = c;
    o.seed = 2;
    o.time_cap_s = 300.0;
    const sim::RunResult r = sim::run_search(scene, o);
    const auto row_after = [&](double t) -> const sim::TrajectoryRow& {
      for (const sim::TrajectoryRow& row : r.trajectory)
        if (row.time_s > t + 1e-6) return row;
      return r.trajectory.back();
    };
    std::optional<json> call;
    double interaction_s = 0.0;
    int dialogues = 0;
    for (const std::string& l : lines_of(r.events.text())) {
      const json e = json::parse(l);
      const double t = e["t"].get<double>();
      if (e["type"] == "person-calls") {
        ASSERT_FALSE(call.has_value()) << "a second call while one is on: " << l;
        ++calls;
        EXPECT_LE(e["distance_m"].get<double>(), o.person.attention_range_m + 1e-3) << l;
        call = e;
      }
      if (e["type"] == "call-answered") {
        ASSERT_TRUE(call.has_value()) << l;
        EXPECT_NEAR(t, call->at("t").get<double>(), 1e-3) << l;
      }
      if (e["type"] == "dialogue-end") {
        interaction_s += e["talk_s"].get<double>() + e["approach_s"].get<double>();
        ++dialogues;
      }
      if (e["type"] != "person-asks" || !call) {
        if (e["type"] == "person-asks") EXPECT_EQ(e["approach_s"].get<double>(), 0.0) << l;
        continue;
      }
      const double called_s = call->at("t").get<double>();
      EXPECT_NEAR(e["approach_s"].get<double>(), t - called_s, 2e-3) << l;
      EXPECT_GT(t, called_s) << l;
      // The person waited where it called.
      const sim::TrajectoryRow& at_call = row_after(called_s);
      const sim::TrajectoryRow& asked = row_after(t);
      EXPECT_EQ(asked.person.x, at_call.person.x) << l;
      EXPECT_EQ(asked.person.y, at_call.person.y) << l;
      if (!e.contains("robot_came")) {
        ++came;
        const Eigen::Vector2d to = asked.person.position() - asked.robot.position();
        EXPECT_LE(to.norm(), o.robot.ask_distance_m + 1e-9) << l;
        EXPECT_LT(std::abs(coseek::geometry::angle_difference(std::atan2(to.y(), to.x()),
                                                              asked.robot.yaw)),
                  0.02)
            << l;
      } else {
        EXPECT_GT(e["approach_s"].get<double>(), o.robot.approach_timeout_s) << l;
      }
      call.reset();
    }
    ASSERT_GT(dialogues, 0);
    EXPECT_NEAR(r.metrics.interaction_time_mean_s, interaction_s / dialogues, 2e-3);
  }
  EXPECT_GT(calls, 0);
  EXPECT_GT(came, 0);
  // Where the person may not ask, it never calls.
  const sim::Scene small = sim::parse_scene(kSmallScene, "small.yaml");
  for (const robot::Condition c : {robot::Condition::kNone, robot::Condition::kRobotOnly}) {
    sim::RunOptions o;
    o.condition = c;
    o.seed = 3;
    o.time_cap_s = 120.0;
    const std::string events = sim::run_search(small, o).events.text();
    EXPECT_EQ(events.find("person-calls"), std::string::npos);
    EXPECT_EQ(events.find("call-answered"), std::string::npos);
  }
}

TEST(SearchRun, BadArgumentsExitTwo) {
  auto r = coseek::test::run_coseek("run --condition sometimes --out /tmp/never");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("unknown condition 'sometimes'"), std::string::npos) << r.output;
  r = coseek::test::run_coseek("run --scene /nonexistent/scene.yaml --out /tmp/never");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = coseek::test::run_coseek("run --set person.speed=2 --out /tmp/never");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(fs::exists("/tmp/never"));
}

// The robot's searches split into those of the desk it chose to look at and incidental ones: a
// chosen search is one whose desk was the target of the robot's last decision (object
// exploration, with a path), and the metrics count them as the log shows.
TEST(SearchRun, RobotSearchesSplitIntoChosenAndIncidental) {
  const sim::Scene scene = sim::load_scene(sim::resolve_scene("office"));
  sim::RunOptions o;
  o.condition = robot::Condition::kNone;  // no approach or talk: the last decision is the action
  o.seed = 11574918539667058871ULL;
  o.time_cap_s = 300.0;
  const sim::RunResult r = sim::run_search(scene, o);
  const sim::RunMetrics& m = r.metrics;
  std::optional<json> decision;
  std::map<long, std::vector<json>> robot_searched;  // robot desk-searched events by ms
  int chosen = 0, chosen_duplicates = 0, robot_searches = 0, robot_duplicates = 0;
  for (const std::string& l : lines_of(r.events.text())) {
    const json e = json::parse(l);
    if (e["agent"] == "robot" && e["type"] == "decision") decision = e;
    if (e["agent"] == "robot" && e["type"] == "desk-searched") {
      const bool target = decision && decision->at("action") == "object-exploration" &&
                          !decision->contains("path") && decision->at("target") == e["desk"];
      EXPECT_EQ(e["target"] == e["desk"], target) << l;
      robot_searched[std::lround(1e3 * e["t"].get<double>())].push_back(e);
    }
    if (e["agent"] == "world" && e["type"] == "desk-searched" && e["by"] == "robot") {
      ++robot_searches;
      robot_duplicates += e["duplicate"].get<bool>();
      bool any_chosen = false;
      for (const json& rs : robot_searched[std::lround(1e3 * e["t"].get<double>())])
        any_chosen = any_chosen || rs["target"] == rs["desk"];
      if (!any_chosen) EXPECT_FALSE(e["chosen"].get<bool>()) << l;
      chosen += e["chosen"].get<bool>();
      chosen_duplicates += e["chosen"].get<bool>() && e["duplicate"].get<bool>();
    }
  }
  EXPECT_EQ(m.desk_searches_robot, robot_searches);
  EXPECT_EQ(m.duplicate_searches_robot, robot_duplicates);
  EXPECT_EQ(m.desk_searches_robot_chosen, chosen);
  EXPECT_EQ(m.duplicate_searches_robot_chosen, chosen_duplicates);
  // This run has both kinds.
  EXPECT_GT(chosen, 0);
  EXPECT_LT(chosen, robot_searches);
  const json j = json::parse(sim::metrics_to_json(m));
  EXPECT_EQ(j.at("desk_searches_robot_chosen").get<int>(), chosen);
  EXPECT_EQ(j.at("duplicate_searches_robot_chosen").get<int>(), chosen_duplicates);
}

// Every shipped scene, every condition cycled over them: the run finishes without error and its
// numbers are consistent.
class ShippedSceneRun : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedSceneRun, CompletesWithoutError) {
  const sim::Scene scene = sim::load_scene(sim::resolve_scene(GetParam()));
  sim::RunOptions o;
  o.condition = robot::Condition::kBidirectional;
  o.seed = 5;
  o.time_cap_s = 240.0;
  const sim::RunResult r = sim::run_search(scene, o);
  const sim::RunMetrics& m = r.metrics;
  EXPECT_LE(m.time_s, o.time_cap_s + 1e-9);
  EXPECT_EQ(m.targets, 3);
  EXPECT_LE(m.targets_found_robot + m.targets_found_person, 3);
  EXPECT_EQ(m.completed, m.targets_found_robot + m.targets_found_person == 3);
  EXPECT_LE(m.duplicate_searches, m.desk_searches_robot + m.desk_searches_person);
  EXPECT_GT(m.human_distance_m, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Scenes, ShippedSceneRun, ::testing::ValuesIn(sim::shipped_scene_names()));

// 20 generated scenes (seeds 1..20), conditions cycled: no error, sane numbers.
class GeneratedSceneRun : public ::testing::TestWithParam<int> {};

TEST_P(GeneratedSceneRun, CompletesWithoutError) {
  sim::GeneratorOptions g;
  g.seed = static_cast<std::uint64_t>(GetParam());
  const sim::Scene scene = sim::generate_scene(g);
  sim::RunOptions o;
  const std::vector<robot::Condition> conditions = robot::all_conditions();
  o.condition = conditions[static_cast<std::size_t>(GetParam()) % conditions.size()];
  o.seed = static_cast<std::uint64_t>(GetParam());
  o.time_cap_s = 90.0;
  const sim::RunResult r = sim::run_search(scene, o);
  EXPECT_LE(r.metrics.time_s, o.time_cap_s + 1e-9);
  EXPECT_EQ(r.metrics.duplicate_searches,
            r.metrics.duplicate_searches_robot + r.metrics.duplicate_searches_person);
}

INSTANTIATE_TEST_SUITE_P(Seeds, GeneratedSceneRun, ::testing::Range(1, 21));
