#pragma once
// The robot's autonomy (thesis chapters 3-4): its sensors through the perception and mapping
// pipeline (it never reads the true scene: the person and the apples reach it only through its
// detectors), the reasoning library for its decisions (about 1 Hz and on events), navigation along
// travel-time paths on its own map, head pan/tilt to the chosen view, and its side of the dialogue.
// Sensor data come in through RobotSensors; its commands go out as its pose, head angles and
// dialogue calls. World metres; the pose is exact unless the sensors localise the base.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coseek/core/event_log.hpp"
#include "coseek/geometry/pose.hpp"
#include "coseek/mapping/label_map.hpp"
#include "coseek/mapping/laser_scan.hpp"
#include "coseek/mapping/occupancy_grid.hpp"
#include "coseek/perception/desk.hpp"
#include "coseek/perception/rgbd_frame.hpp"
#include "coseek/reasoning/action_planning.hpp"
#include "coseek/reasoning/dialogue.hpp"
#include "coseek/reasoning/fmm_travel_times.hpp"
#include "coseek/reasoning/person_questions.hpp"
#include "coseek/reasoning/route_estimation.hpp"
#include "coseek/reasoning/route_prediction.hpp"
#include "coseek/robot/conditions.hpp"
#include "coseek/robot/messages.hpp"

namespace coseek::mapping {
class VoxelMap;
}

namespace coseek::robot {

// The robot's sensor door: what its drivers deliver. The simulator renders from the robot's
// commanded pose (its base follows the commands exactly); a driver on a real robot, or a replay
// of a recording, returns its latest data and the localised base pose.
class RobotSensors {
 public:
  virtual ~RobotSensors() = default;
  [[nodiscard]] virtual mapping::LaserScan scan(const geometry::Pose2& base, double time_s) = 0;
  // The frame stays valid until the next call (its buffers are reused). Its world_T_camera is
  // the pose the robot maps it with.
  [[nodiscard]] virtual const perception::RgbdFrame& rgbd(const geometry::Pose2& base,
                                                          double pan_rad, double tilt_rad,
                                                          double time_s) = 0;
  // The base pose from localisation at the start of a step, if the driver has one; none: the base
  // is where the robot's own motion took it (the simulator).
  [[nodiscard]] virtual std::optional<geometry::Pose2> base_pose(double /*time_s*/) {
    return std::nullopt;
  }
};

// The robot's route estimation bound: 20000 visit orders (a handful of desks rarely needs more)
// instead of the library's 200000; every other field keeps its in-class default.
[[nodiscard]] inline reasoning::RouteEstimationOptions robot_estimation_defaults() {
  reasoning::RouteEstimationOptions o;
  o.max_nodes = 20000;
  return o;
}

struct RobotOptions {
  // HSR-like base (thesis 5.1).
  double speed_mps = 0.3;
  double turn_rate_rad_s = 0.8;
  double head_rate_rad_s = 1.5;
  double radius_m = 0.25;  // footprint; the planning grid is inflated by it
  // Sensor and decision rates.
  double laser_rate_hz = 10.0;
  double camera_rate_hz = 2.0;
  double decision_rate_hz = 1.0;
  // Mapping.
  double grid_resolution_m = 0.05;
  double voxel_resolution_m = 0.05;
  double camera_max_range_m = 3.5;
  int depth_stride = 2;  // every n-th depth pixel in u and v goes into the voxel map
  // A desk counts as searched once this fraction of its top has been seen (issue F).
  double searched_fraction = 0.9;
  // Dialogue: the robot walks to within this of the person (and needs it in view) to ask.
  double ask_distance_m = 2.0;
  // Least time between the end of a dialogue (whoever asked) and the robot's next question.
  double ask_cooldown_s = 20.0;
  // A desk the person said it searches next (its answer to "Where will you search next?", or its
  // "Have you searched there?" answered No) is its plan for this long at most: no prediction
  // question while it holds (the answer is known), and the desk is left to the person.
  double told_intention_max_s = 30.0;
  // The person is "unseen" after this long without a detection; the next sighting starts a route
  // estimation (thesis 3.3.1).
  double person_unseen_after_s = 2.0;
  // While the person is out of sight the prediction runs from its last sighting (thesis 3.3.2),
  // at most this often (in view: every 2 s).
  double unseen_prediction_interval_s = 6.0;
  // A person seen standing within this of a detected desk for at least observed_search_min_s is
  // seen searching it: the desk is marked searched by the person (the estimation of thesis 3.3.1
  // covers the unseen stretches; this covers the seen ones).
  double observed_search_distance_m = 1.3;
  double observed_search_min_s = 3.0;
  // Searched-desk rule (docs/robot_agent.md): besides searched_fraction of its polygon cells seen
  // from above, the polygon must be at least this large and this fraction of the ring of cells
  // around it (0.15 m wide) must have been inside the camera's view at desk-top height, so that
  // a desk cut by the image border (half seen) is not taken for a whole small desk.
  double searched_min_area_m2 = 0.3;
  double searched_ring_fraction = 0.9;
  // At a desk viewpoint the robot waits this long for the desk to become searched; after
  // desk_view_attempts viewpoints without it the desk is left (its rest counted as seen).
  double viewpoint_dwell_s = 4.0;
  int desk_view_attempts = 3;
  // Gives up approaching the person for a question after this long.
  double approach_timeout_s = 30.0;
  // Voxel band projected into the navigation map on top of the laser plane (desk tops, chair
  // seats, shelves' overhangs), m above the floor.
  double obstacle_min_z_m = 0.35;
  double obstacle_max_z_m = 1.5;
  // Body (HSR-like, docs/robot_agent.md "Body"): an upright cylinder of body_radius_m from
  // obstacle_min_z_m to body_height_m, checked with FCL against the robot's voxel map for
  // viewpoints and frontier goals; the obstacle band above stops at body_height_m (what is
  // higher passes over the body). The head camera's height is robot::HeadOptions'.
  double body_radius_m = 0.215;
  double body_height_m = 1.0;

  // ---- Reasoning (thesis chapters 3-4) ----
  // When the robot asks (reasoning::question_policy_names(): "never", "thesis"); conditions in
  // which the robot may not ask use "never" whatever this says.
  std::string question_policy = "thesis";
  // The options of the reasoning library, one config section each (visit_reasoning_sections).
  // planning's robot_speed_mps, robot_radius_m, max_view_range_m and camera_height_m are not read
  // from here: the robot sets them from speed_mps, radius_m, camera_max_range_m and its head.
  reasoning::RouteEstimationOptions estimation = robot_estimation_defaults();
  reasoning::RoutePredictionOptions prediction;
  reasoning::FmmTravelTimeOptions travel;  // the person's travel times, as the robot models them
  reasoning::QuestionOptions questions;
  reasoning::PersonQuestionOptions answers;  // the robot's answers to the person's questions
  reasoning::ActionPlanningOptions planning;
};

// Every tunable field by name (doubles, ints, bools), for the `robot:` section of the YAML config
// and `--set`. A field added to RobotOptions must be added here and to config/default.yaml.
template <class Visitor>
void visit_options(RobotOptions& o, Visitor&& v) {
  v("speed_mps", o.speed_mps);
  v("turn_rate_rad_s", o.turn_rate_rad_s);
  v("head_rate_rad_s", o.head_rate_rad_s);
  v("radius_m", o.radius_m);
  v("laser_rate_hz", o.laser_rate_hz);
  v("camera_rate_hz", o.camera_rate_hz);
  v("decision_rate_hz", o.decision_rate_hz);
  v("grid_resolution_m", o.grid_resolution_m);
  v("voxel_resolution_m", o.voxel_resolution_m);
  v("camera_max_range_m", o.camera_max_range_m);
  v("depth_stride", o.depth_stride);
  v("searched_fraction", o.searched_fraction);
  v("ask_distance_m", o.ask_distance_m);
  v("ask_cooldown_s", o.ask_cooldown_s);
  v("told_intention_max_s", o.told_intention_max_s);
  v("person_unseen_after_s", o.person_unseen_after_s);
  v("unseen_prediction_interval_s", o.unseen_prediction_interval_s);
  v("observed_search_distance_m", o.observed_search_distance_m);
  v("observed_search_min_s", o.observed_search_min_s);
  v("searched_min_area_m2", o.searched_min_area_m2);
  v("searched_ring_fraction", o.searched_ring_fraction);
  v("viewpoint_dwell_s", o.viewpoint_dwell_s);
  v("desk_view_attempts", o.desk_view_attempts);
  v("approach_timeout_s", o.approach_timeout_s);
  v("obstacle_min_z_m", o.obstacle_min_z_m);
  v("obstacle_max_z_m", o.obstacle_max_z_m);
  v("body_radius_m", o.body_radius_m);
  v("body_height_m", o.body_height_m);
  // Reasoning.
  v("question_policy", o.question_policy);
}

// ---- The reasoning sections of the config (estimation, prediction, travel, questions, answers,
// planning): each lists the fields a researcher tunes by key. Left out: what RobotOptions sets
// (planning's speed, radius, view range, camera height), what describes the camera rather than a
// choice (planning's frustum and head tilts), what the robot does not use (planning's voxel
// occlusion: it plans with the grid), switches that change no result (planning.prune, the
// trace) and wall-clock bounds (estimation.max_wall_time_s: not deterministic). A field added
// here also goes into config/default.yaml and gets a range in sim/src/run_config.cpp.
template <class Visitor>
void visit_options(reasoning::RouteEstimationOptions& o, Visitor&& v) {
  v("desk_search_time_s", o.desk_search_time_s);
  v("desk_match_fraction", o.desk_match_fraction);
  v("overrun_fraction", o.overrun_fraction);
  v("max_nodes", o.max_nodes);
  v("max_candidates", o.max_candidates);
  v("direct_route_is_candidate", o.direct_route_is_candidate);
}

template <class Visitor>
void visit_options(reasoning::RoutePredictionOptions& o, Visitor&& v) {
  v("horizon_s", o.horizon_s);
  v("branch_window_s", o.branch_window_s);
  v("desk_search_time_s", o.desk_search_time_s);
  v("frontier_time_s_per_m", o.frontier_time_s_per_m);
  v("max_candidates", o.max_candidates);
}

template <class Visitor>
void visit_options(reasoning::FmmTravelTimeOptions& o, Visitor&& v) {
  v("walking_speed_mps", o.walking_speed_mps);
  v("unknown_speed_mps", o.unknown_speed_mps);
  v("same_frontier_min_stay_s", o.same_frontier_min_stay_s);
  v("fmm_order", o.fmm_order);
}

template <class Visitor>
void visit_options(reasoning::QuestionOptions& o, Visitor&& v) {
  v("deviation_gap_threshold_s", o.deviation_gap_threshold_s);
  v("open_question_when", o.open_question_when);
}

template <class Visitor>
void visit_options(reasoning::PersonQuestionOptions& o, Visitor&& v) {
  v("attention_range_m", o.attention_range_m);
  v("pointing_margin_rad", o.pointing.margin_rad);
  v("cluster_max_desks", o.clusters.max_desks);
  v("cluster_max_gap_m", o.clusters.max_gap_m);
}

template <class Visitor>
void visit_options(reasoning::ActionPlanningOptions& o, Visitor&& v) {
  v("candidate_spacing_m", o.candidate_spacing_m);
  v("min_desk_distance_m", o.min_desk_distance_m);
  v("max_desk_distance_m", o.max_desk_distance_m);
  v("yaw_step_rad", o.yaw_step_rad);
  v("desk_height_m", o.desk_height_m);
  v("travel_decay_per_s", o.travel_decay_per_s);
  v("person_area_radius_m", o.person_area_radius_m);
  v("person_area_fraction", o.person_area_fraction);
  v("leave_predicted_desks", o.leave_predicted_desks);
}

// Calls f(section, visit) for each reasoning section, visit(v) calling v(key, field) per field.
template <class F>
void visit_reasoning_sections(RobotOptions& o, F&& f) {
  f("estimation", [&](auto&& v) { visit_options(o.estimation, v); });
  f("prediction", [&](auto&& v) { visit_options(o.prediction, v); });
  f("travel", [&](auto&& v) { visit_options(o.travel, v); });
  f("questions", [&](auto&& v) { visit_options(o.questions, v); });
  f("answers", [&](auto&& v) { visit_options(o.answers, v); });
  f("planning", [&](auto&& v) { visit_options(o.planning, v); });
}

// A desk the robot finished searching (its own detection; the run maps it to the true desk).
struct RobotSearchedDesk {
  int robot_desk_id = 0;
  std::vector<Eigen::Vector2d> polygon;
  Eigen::Vector2d centre_m = Eigen::Vector2d::Zero();
  // The desk the robot was going to or looking at by choice (object exploration) when this one
  // reached the searched fraction; -1 while it explored a frontier, approached or talked to the
  // person. A search is the robot's chosen one when this is robot_desk_id, else incidental.
  int target_desk_id = -1;
};

struct RobotStepResult {
  std::vector<RobotSearchedDesk> searched_desks;   // reached the searched fraction this step
  std::vector<Eigen::Vector3d> target_detections;  // apples detected for the first time (world)
  std::optional<double> decision_wall_ms;          // when a decision ran this step
};

// The oracle condition's free knowledge of the person (true desks as top outlines).
struct OracleFeed {
  Eigen::Vector2d person_m = Eigen::Vector2d::Zero();
  std::vector<std::vector<Eigen::Vector2d>> searched_desk_outlines;
  std::optional<std::vector<Eigen::Vector2d>> next_desk_outline;
};

struct RobotCounters {
  std::size_t scans = 0;
  std::size_t frames = 0;
  std::size_t decisions = 0;
  std::size_t person_sightings = 0;
  std::size_t estimations = 0;
  std::size_t predictions = 0;
  std::size_t replans = 0;
};

// Wall time spent per stage (seconds, for the run's timing.json; never in metrics or events).
struct RobotTiming {
  double laser_s = 0.0;       // laser scans into the occupancy grid and the planning maps
  double mapping_s = 0.0;     // frames into the voxel map, desk tracking, coverage
  double perception_s = 0.0;  // apple and person detection
  double reasoning_s = 0.0;   // route estimation and prediction, questions, answers
  double navigation_s = 0.0;  // action planning, paths, motion
};

// What the robot is doing (trajectories.csv holds to_string of it).
enum class RobotActivity {
  kIdle,
  kExploringFrontier,
  kGoingToDesk,
  kViewingDesk,
  kApproachingPerson,
  kTalking,
};
// "idle", "exploring-frontier", "going-to-desk", "viewing-desk", "approaching-person", "talking".
[[nodiscard]] const char* to_string(RobotActivity activity);

// Where the robot stands with the person's call for its attention (thesis 4.2, 4.3.1): none,
// coming to the person, there and facing it (the person may ask), or given up after
// approach_timeout_s (the person asks from where it stands).
enum class CallState { kNone, kComing, kFacing, kGaveUp };
// "none", "coming", "facing", "gave-up".
[[nodiscard]] const char* to_string(CallState state);

class RobotAgent {
 public:
  // Only the start pose comes from the scene; `seed` is the robot's stream; `log` may be null.
  RobotAgent(const geometry::Pose2& start, Condition condition, const RobotOptions& options,
             std::uint64_t seed, EventLog* log);
  ~RobotAgent();
  RobotAgent(RobotAgent&&) noexcept;
  RobotAgent& operator=(RobotAgent&&) noexcept;

  // One fixed step: sense at the sensor rates, decide at the decision rate and on events (a desk
  // searched, the person seen again, a blocked path), move unless talking.
  RobotStepResult step(double time_s, double dt_s, RobotSensors& sensors);
  void set_talking(bool talking);

  // ---- Dialogue ----
  // A question the robot is ready to ask now (it has approached the person and sees it); only
  // called where the condition allows.
  [[nodiscard]] std::optional<RobotQuestion> want_to_ask(double time_s);
  void hear(const RobotQuestion& question, const reasoning::Answer& answer, double time_s);
  // A dialogue (either way) ended: the question cooldown counts from here.
  void dialogue_ended(double time_s);
  // The person's question (thesis 4.3.3), from the person's true position (it stands in view).
  [[nodiscard]] RobotReply answer(const reasoning::PersonQuestion& question,
                                  const Eigen::Vector2d& person_m, double time_s);
  // ---- The person's call (thesis 4.2, 4.3.1, 4.3.3) ----
  // The person called the robot's attention from `person_m` (where it waits; the call tells the
  // robot where it comes from). The robot answers "Is there anything I can help?", stops what it
  // does and drives to within ask_distance_m of the person, then turns to face it. Ignored where
  // the condition does not let the person ask, and while a call is already on.
  void called(const Eigen::Vector2d& person_m, double time_s);
  [[nodiscard]] CallState call_state() const;
  // The robot's answer() to the person's question ends the call.

  // An apple was found (by either agent): the robot stops counting it.
  void told_target_found(const Eigen::Vector3d& position, double time_s);

  // ---- Oracle condition ----
  void oracle(const OracleFeed& feed, double time_s);

  // ---- State ----
  [[nodiscard]] geometry::Pose2 pose() const;
  [[nodiscard]] double pan_rad() const;
  [[nodiscard]] double tilt_rad() const;
  [[nodiscard]] double distance_m() const;
  [[nodiscard]] const mapping::OccupancyGrid& occupancy() const;
  [[nodiscard]] const mapping::VoxelMap& voxel_map() const;
  // Occupancy, desk ids, frontiers and coverage (robot seen, person searched / predicted, paths).
  [[nodiscard]] const mapping::LabelMap& label_map() const;
  [[nodiscard]] const std::vector<perception::Desk>& desks() const;
  [[nodiscard]] const RobotCounters& counters() const;
  [[nodiscard]] const RobotTiming& timing() const;
  [[nodiscard]] RobotActivity activity() const;
  [[nodiscard]] const RobotOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coseek::robot
