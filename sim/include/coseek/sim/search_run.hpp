#pragma once
// One simulated search run (issue F, thesis chapter 5): a robot and a person search a scene for
// the trial's apples under one communication condition, on a fixed time step, until all apples
// are found or the time cap. Every random stream is derived from the trial seed, so a run is the
// same at any number of parallel jobs. Metrics follow thesis 5.3.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "coseek/robot/conditions.hpp"
#include "coseek/robot/robot_agent.hpp"
#include "coseek/sim/person.hpp"
#include "coseek/sim/scene.hpp"

namespace coseek::sim {

// Dialogue durations (s): log-normal talk times whose means, plus the approach the run simulates,
// match the thesis's interaction times (5.4: 9.21 s robot-to-person, 13.3 s person-to-robot in the
// one-way conditions; 15.9 s and 11.9 s in the bidirectional one). docs/experiments.md says how.
struct DialogueTimingOptions {
  double robot_asks_mean_s = 8.0;
  double person_asks_mean_s = 11.9;
  double robot_asks_bidirectional_mean_s = 18.0;
  double person_asks_bidirectional_mean_s = 16.0;
  double sigma_log = 0.35;  // spread of the log-normal
  double minimum_s = 2.0;
};

struct RunOptions {
  robot::Condition condition = robot::Condition::kBidirectional;
  std::uint64_t seed = 1;
  double dt_s = 0.1;               // fixed step: the laser period
  double time_cap_s = 900.0;       // not completed after this
  double target_match_m = 0.3;     // a robot detection within this of an apple finds it
  double coverage_sample_s = 5.0;  // map coverage over time, every this many seconds
  PersonOptions person;
  robot::RobotOptions robot;
  DialogueTimingOptions dialogue;
};

template <class Visitor>
void visit_options(DialogueTimingOptions& o, Visitor&& v) {
  v("robot_asks_mean_s", o.robot_asks_mean_s);
  v("person_asks_mean_s", o.person_asks_mean_s);
  v("robot_asks_bidirectional_mean_s", o.robot_asks_bidirectional_mean_s);
  v("person_asks_bidirectional_mean_s", o.person_asks_bidirectional_mean_s);
  v("sigma_log", o.sigma_log);
  v("minimum_s", o.minimum_s);
}

// The `run:` section (condition and seed come from the command line).
template <class Visitor>
void visit_run_fields(RunOptions& o, Visitor&& v) {
  v("dt_s", o.dt_s);
  v("time_cap_s", o.time_cap_s);
  v("target_match_m", o.target_match_m);
  v("coverage_sample_s", o.coverage_sample_s);
}

// Reads a YAML config (sections run, dialogue, person, robot and the robot's reasoning sections
// estimation, prediction, travel, questions, answers, planning; every key optional, unknown keys
// rejected) over `base`, then applies `overrides` ("section.key=value"). Every value is checked
// against its type and valid range (docs/experiments_cli.md lists them), then the whole against
// the orders some pairs keep (robot.obstacle_min_z_m below robot.obstacle_max_z_m, ...). Throws
// coseek::Error naming the key, with FILE:LINE:COLUMN for a value from the file and the override
// for one from `overrides`. An empty path reads no file.
[[nodiscard]] RunOptions load_run_options(const std::filesystem::path& path,
                                          const std::vector<std::string>& overrides = {},
                                          RunOptions base = {});
// The checks of load_run_options on options built in code: throws coseek::Error naming the first
// key out of its range.
void validate_run_options(const RunOptions& options);
// The effective options as YAML (the same sections; round-trips through load_run_options).
[[nodiscard]] std::string run_options_to_yaml(const RunOptions& options);

// One option of the config: "section.key", its type ("a finite number", "an integer", "true or
// false", "one of never, thesis"), its valid range ("> 0", "in [0, 1]"; empty for booleans and
// names) and its value in `options` as config.yaml writes it.
struct RunOptionInfo {
  std::string key;
  std::string type;
  std::string valid;
  std::string value;
};
[[nodiscard]] std::vector<RunOptionInfo> describe_run_options(const RunOptions& options = {});

// thesis 5.3 and issue F. Deterministic: no wall-clock figure is in here (see RunTiming).
struct RunMetrics {
  std::string scene;
  robot::Condition condition = robot::Condition::kNone;
  std::uint64_t seed = 0;
  double time_s = 0.0;
  bool completed = false;
  int targets = 0;
  int targets_found_robot = 0;
  int targets_found_person = 0;
  int desk_searches_robot = 0;
  int desk_searches_person = 0;
  // Each search of a desk that either agent had already searched (by the truth).
  int duplicate_searches = 0;
  int duplicate_searches_robot = 0;
  int duplicate_searches_person = 0;
  // The robot's searches of the desk it chose to look at (its object-exploration target) and
  // their duplicates; the rest of desk_searches_robot / duplicate_searches_robot are incidental
  // (its camera covered the desk while it looked at another, drove or approached the person).
  int desk_searches_robot_chosen = 0;
  int duplicate_searches_robot_chosen = 0;
  double robot_distance_m = 0.0;
  double human_distance_m = 0.0;
  double total_distance_m = 0.0;
  int questions_robot_to_human = 0;
  int questions_human_to_robot = 0;
  double dialogue_time_s = 0.0;
  double interaction_time_mean_s = 0.0;  // approach + talk, per dialogue (0 without dialogue)
  // Fraction of the scene's free floor the robot's map knows, sampled every coverage_sample_s.
  std::vector<std::pair<double, double>> coverage_over_time;
  int decisions = 0;
};

// Wall-clock figures of a run (timing.json; not deterministic, kept out of metrics.json).
struct RunTiming {
  double wall_s = 0.0;
  double real_time_factor = 0.0;  // simulated time / wall time
  std::vector<double> decision_wall_ms;
  // Share of wall time per stage: "render", "laser", "mapping", "perception", "reasoning", ...
  std::vector<std::pair<std::string, double>> stage_s;
};

// A run's trajectories: one row per step.
struct TrajectoryRow {
  double time_s = 0.0;
  geometry::Pose2 robot;
  double pan_rad = 0.0;
  double tilt_rad = 0.0;
  geometry::Pose2 person;
  robot::RobotActivity robot_activity = robot::RobotActivity::kIdle;
  std::string person_activity;
};

struct RunResult {
  RunMetrics metrics;
  RunTiming timing;
  EventLog events;
  std::vector<TrajectoryRow> trajectory;
  std::vector<Target> targets;
  // Final state, for the output files.
  std::vector<int> robot_searched_desks;   // true ids, in order (repeats kept)
  std::vector<int> person_searched_desks;  // true ids, in order (repeats kept)
  std::vector<int> duplicate_desks;        // true ids of duplicate searches, in order
};

// (simulated seconds, time cap); may throw to abort.
using RunProgress = std::function<void(double, double)>;

// Runs one search. The robot agent keeps its maps; pass `robot_out` to receive it (final maps).
[[nodiscard]] RunResult run_search(const Scene& scene, const RunOptions& options,
                                   const RunProgress& progress = {},
                                   std::unique_ptr<robot::RobotAgent>* robot_out = nullptr);

// Every scalar metric of metrics.json, in its order, as v(name, field): flags are bool, counts
// int, times and distances double (metrics.json writes each as its type).
template <class Visitor>
void visit_scalar_metrics(const RunMetrics& m, Visitor&& v) {
  v("time_s", m.time_s);
  v("completed", m.completed);
  v("targets", m.targets);
  v("targets_found_robot", m.targets_found_robot);
  v("targets_found_person", m.targets_found_person);
  v("desk_searches_robot", m.desk_searches_robot);
  v("desk_searches_person", m.desk_searches_person);
  v("duplicate_searches", m.duplicate_searches);
  v("duplicate_searches_robot", m.duplicate_searches_robot);
  v("duplicate_searches_person", m.duplicate_searches_person);
  v("desk_searches_robot_chosen", m.desk_searches_robot_chosen);
  v("duplicate_searches_robot_chosen", m.duplicate_searches_robot_chosen);
  v("robot_distance_m", m.robot_distance_m);
  v("human_distance_m", m.human_distance_m);
  v("total_distance_m", m.total_distance_m);
  v("questions_robot_to_human", m.questions_robot_to_human);
  v("questions_human_to_robot", m.questions_human_to_robot);
  v("dialogue_time_s", m.dialogue_time_s);
  v("interaction_time_mean_s", m.interaction_time_mean_s);
  v("decisions", m.decisions);
}

// metrics.json (pretty, keys in a fixed order; deterministic).
[[nodiscard]] std::string metrics_to_json(const RunMetrics& metrics);
// The keys of metrics.json that hold one number per run, in order (experiments summarise these).
[[nodiscard]] std::vector<std::string> scalar_metric_names();
// The value of a scalar metric by name (booleans as 0/1); throws std::out_of_range for others.
[[nodiscard]] double metric_value(const RunMetrics& metrics, const std::string& name);

// Writes metrics.json, timing.json, events.jsonl, trajectories.csv, config.yaml (effective
// options), the robot's final maps (labelmap.png, map.pgm/yaml, octomap.bt, desks.json) and
// paths.png into `dir` atomically (staged, then renamed).
void write_run_outputs(const std::filesystem::path& dir, const Scene& scene,
                       const RunOptions& options, const RunResult& result,
                       const robot::RobotAgent* robot);

}  // namespace coseek::sim
