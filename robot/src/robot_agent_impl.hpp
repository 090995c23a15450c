#pragma once
// The robot agent's state, shared by its source files (private header): robot_agent.cpp (step,
// accessors), robot_sensing.cpp (laser, frames, desk coverage, apples), robot_person.cpp
// (estimation, prediction, dialogue, oracle, answers), robot_navigation.cpp (decisions, base and
// head motion). Its parts with invariants of their own are objects: PersonTracker (the
// sightings), PathFollower (the path), RobotDialogue (the questions on their way).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "coseek/core/stopwatch.hpp"
#include "coseek/geometry/travel_time_field.hpp"
#include "coseek/mapping/height_slice.hpp"
#include "coseek/mapping/voxel_body.hpp"
#include "coseek/perception/color_detector.hpp"
#include "coseek/perception/desk_detector.hpp"
#include "coseek/perception/map_pipeline.hpp"
#include "coseek/reasoning/action_planning.hpp"
#include "coseek/reasoning/dialogue.hpp"
#include "coseek/reasoning/fmm_travel_times.hpp"
#include "coseek/reasoning/person_questions.hpp"
#include "coseek/reasoning/question_policy.hpp"
#include "coseek/reasoning/route_estimation.hpp"
#include "coseek/reasoning/route_prediction.hpp"
#include "coseek/robot/head.hpp"
#include "coseek/robot/robot_agent.hpp"
#include "path_follower.hpp"
#include "person_tracker.hpp"

namespace coseek::robot {

// A per-cell layer that follows the occupancy grid when it grows (cells keep their world place).
template <class T>
struct GridLayer {
  geometry::Grid2 grid;
  std::vector<T> values;
  T fill{};

  void follow(const geometry::Grid2& g) {
    if (g == grid) return;
    std::vector<T> next(g.size(), fill);
    if (grid.size() != 0) {
      const int ox = static_cast<int>(std::lround((grid.origin_x - g.origin_x) / g.resolution));
      const int oy = static_cast<int>(std::lround((grid.origin_y - g.origin_y) / g.resolution));
      for (int y = 0; y < grid.height; ++y) {
        for (int x = 0; x < grid.width; ++x) {
          const geometry::Cell c{x + ox, y + oy};
          if (g.contains(c)) next[g.index(c)] = values[grid.index({x, y})];
        }
      }
    }
    grid = g;
    values = std::move(next);
  }
  [[nodiscard]] T at(const geometry::Cell& c) const { return values[grid.index(c)]; }
  T& ref(const geometry::Cell& c) { return values[grid.index(c)]; }
};

// What the robot keeps per detected desk (by its tracker id).
struct DeskRecord {
  bool searched = false;
  bool abandoned = false;   // viewpoints failed to see more of it: left to the person
  int view_attempts = 0;    // viewpoints reached without the desk becoming searched
  std::size_t cells = 0;    // polygon cells (centre inside)
  std::size_t seen = 0;     // of them seen from above
  double ring_in_view = 0;  // fraction of the ring around it the camera had in view
};

// A travel time kept for the prediction while the person is unseen (robot_person.cpp).
struct KeptTravelTime {
  double time_s = 0.0;
  Eigen::Vector2d from_m, to_m;          // centres of the two places
  double reach_m = 0.0;                  // radii of their cell sets and the margin
  std::size_t from_sig = 0, to_sig = 0;  // their cells (a changed outline is another place)
};

// What a robot question is about: the person's past route between two sightings (thesis 3.3.1)
// or its next one (3.3.2).
enum class QuestionTopic { kEstimation, kPrediction };
[[nodiscard]] const char* to_string(QuestionTopic topic);  // "estimation", "prediction"

// Why the robot decides now, besides the periodic decision (events.jsonl "trigger").
enum class DecisionTrigger {
  kStart,
  kPeriodic,
  kPathBlocked,  // the map now shows a cell of the planned path blocked
  kViewpointReached,
  kPersonSeenAgain,
  kPersonSeenSearching,
  kQuestionPlanned,
  kQuestionDropped,
  kAnswerHeard,
  kPersonIntention,
  kDeskSearched,
  kPersonCalled,  // the call for the robot's attention is over (the person asked)
};
[[nodiscard]] const char* to_string(DecisionTrigger trigger);  // "start", "periodic", ...

// A question waiting until the robot is near the person.
struct PendingQuestion {
  RobotQuestion question;
  QuestionTopic about = QuestionTopic::kEstimation;
  // Candidates' stops (for apply_answer) and what reflecting the selected one needs.
  std::vector<reasoning::RouteCandidate> estimation;
  std::vector<reasoning::PredictionCandidate> prediction;
  reasoning::Place origin, destination;
  double created_s = 0.0;
  nlohmann::json reason;
  std::vector<std::size_t> remaining;  // candidates still open (empty: all)
};

// The desk the person said it searches next (an answer or its own pointing question).
struct ToldIntention {
  int desk = 0;
  double time_s = 0.0;
};

// The robot's side of the dialogue: its questions on their way (planned, waiting out the
// cooldown, being answered) and what the person told it.
struct RobotDialogue {
  std::optional<PendingQuestion> pending;   // planned: asked once the robot is near the person
  std::optional<PendingQuestion> deferred;  // an estimation question waiting out the cooldown
  std::optional<PendingQuestion> asked;     // the question the run is answering now
  double last_question_s = -1e9;
  double last_dialogue_end_s = -1e9;  // the end of the last dialogue, whoever asked
  std::optional<ToldIntention> told_next;
  // Time since the last question or dialogue, whoever asked: the question cooldown.
  [[nodiscard]] double since_last_s(double t) const {
    return t - std::max(last_question_s, last_dialogue_end_s);
  }
};

// The person's call for the robot's attention while the robot comes (thesis 4.2, 4.3.1).
struct PersonCall {
  Eigen::Vector2d person_m = Eigen::Vector2d::Zero();  // where the person called from and waits
  double called_s = 0.0;
  CallState state = CallState::kComing;
  double next_plan_s = 0.0;  // no path yet: planned again at the decision rate
};

// An estimated route the robot wrote into its map (a unique candidate, or the one an answer
// selected) that passes through the unknown: when one of its frontiers vanishes, the passage is
// estimated again inside the newly known area (thesis 3.3.1, robot_person.cpp).
struct StoredEstimation {
  reasoning::RouteCandidate candidate;
  reasoning::Place origin, destination;
  double from_s = 0.0, to_s = 0.0;  // the sightings it is about
  std::set<int> desks_then;         // desk ids known when it was estimated
};

// thesis 3.3.1 (end): the re-estimation of a stored route one of whose passage frontiers is no
// longer among `frontiers` (the current ones): the passage again with the desks of the newly known
// area (those not known when the route was estimated) and the current frontiers
// (reasoning::reestimate_after_vanished), spliced back into the route.
struct Reestimation {
  int vanished_frontier = 0;
  std::vector<reasoning::DeskInfo> area_desks;
  std::optional<reasoning::ReestimationProblem> problem;
  std::optional<reasoning::EstimationResult> sub;  // none: no stay to estimate
  std::vector<reasoning::RouteCandidate> spliced;  // the stored route with its passage replaced
};
// nullopt while every frontier the route passes through still exists (robot_person.cpp).
[[nodiscard]] std::optional<Reestimation> reestimate_stored(
    const StoredEstimation& stored, const std::vector<reasoning::DeskInfo>& desks,
    const std::vector<reasoning::FrontierInfo>& frontiers,
    const reasoning::TravelTimeOracle& travel, const reasoning::RouteEstimationOptions& options);

struct RobotAgent::Impl {
  Impl(const geometry::Pose2& start, Condition condition, const RobotOptions& options,
       std::uint64_t seed, EventLog* log);

  // ---- configuration ----
  RobotOptions options;
  Condition condition;
  std::uint64_t seed;
  EventLog* log;
  HeadOptions head;
  perception::ColorDetector detector;
  std::unique_ptr<reasoning::QuestionPolicy> policy;
  reasoning::ActionPlanningOptions planning;
  reasoning::ViewpointCache viewpoint_cache;  // plan_action's viewpoint counts between decisions

  // ---- body ----
  geometry::Pose2 pose;
  double pan_rad = 0.0;
  double tilt_rad = -0.35;
  double distance_m = 0.0;
  bool talking = false;
  std::vector<Eigen::Vector2d> path_taken;  // positions, for the map's robot path layer

  // ---- mapping ----
  perception::MapPipeline pipeline;
  perception::DeskTracker tracker;
  std::unique_ptr<mapping::HeightSlice> obstacle_band;  // what the laser plane misses
  geometry::Grid2 grid;                                 // current occupancy grid
  std::vector<std::uint8_t> nav_states;                 // laser states + obstacle band
  // The body against the voxel map (FCL) for plan_action's viewpoints and frontier goals; made
  // at the first decision (robot_navigation.cpp).
  std::unique_ptr<mapping::VoxelBodyChecker> body_check;
  GridLayer<float> top_z;                 // highest depth point in the desk band (NaN: none)
  GridLayer<std::uint8_t> plane_in_view;  // the desk-top plane was inside a camera frustum
  mapping::LabelMap labels;
  std::vector<perception::Desk> desks;
  std::map<int, DeskRecord> desk_records;
  std::vector<mapping::Frontier> frontiers;
  std::vector<reasoning::FrontierInfo> frontier_infos;
  std::optional<Eigen::Isometry3d> last_integrated_camera;
  bool labels_dirty = true;

  // ---- travel times ----
  geometry::SpeedMap robot_speeds;  // inflated by the footprint radius
  std::unique_ptr<reasoning::FmmTravelTimes> person_travel;
  std::vector<geometry::SpeedMap::Change> pending_person_changes;
  bool rebuild_travel = true;
  // thesis 3.3.2, prediction while the person is unseen: its origin stays the last sighting, so
  // the travel times found since then are kept until the map changes within reach of them
  // (robot_person.cpp, KeptTravelTimes). Key: from (kind, id), to (kind, id).
  std::map<std::tuple<int, int, int, int>, KeptTravelTime> kept_travel;
  double kept_travel_from_s = -1e9;               // the sighting the kept times start from
  std::vector<reasoning::Place> reflected_stops;  // the unique prediction last written
  double reflected_from_s = -1e9;                 // from that sighting

  // ---- targets ----
  std::vector<Eigen::Vector3d> reported_targets;
  std::vector<Eigen::Vector3d> found_targets;

  // ---- person ----
  PersonTracker person_track;
  // Desks held searched (or to be searched) by the person, whatever told the robot: their
  // current outlines are marked kSearchedByPerson (an outline grows as more of the desk is seen).
  std::set<int> person_desks;
  std::map<int, std::vector<Eigen::Vector2d>> person_desk_marked;  // outline last marked, by id
  double last_prediction_s = -1e9;
  RobotDialogue dialogue;
  std::size_t oracle_marked = 0;  // searched outlines of the oracle feed already marked
  std::vector<Eigen::Vector2d> oracle_next;

  // ---- decisions and navigation ----
  reasoning::RobotSearchHistory history;
  std::optional<reasoning::PlannedAction> action;
  PathFollower route;  // the path to the current goal
  RobotActivity activity = RobotActivity::kIdle;
  double next_decision_s = 0.0;
  bool decide_now = true;
  DecisionTrigger decide_reason = DecisionTrigger::kStart;
  double dwell_until_s = 0.0;
  bool at_goal = false;
  std::optional<double> face_yaw_rad;  // at a frontier viewpoint: turn the base (and laser) to it
  std::optional<Eigen::Vector2d> blocked_replan_at;  // where the last path-blocked replan ran

  // ---- timers and counters ----
  double next_laser_s = 0.0;
  double next_camera_s = 0.0;
  RobotCounters counters;
  RobotTiming timing;

  // ---- robot_agent.cpp ----
  void event(double t, const std::string& type, const nlohmann::json& fields);

  // ---- robot_sensing.cpp ----
  // Returns true when the grid grew.
  bool sync_grid();
  void sense_laser(double t, RobotSensors& sensors);
  void sense_camera(double t, RobotSensors& sensors, RobotStepResult& result);
  void mark_top_and_view(const perception::RgbdFrame& frame);
  void update_desk_status(double t, RobotStepResult& result);
  void update_nav_state(std::size_t index, std::vector<geometry::SpeedMap::Change>& changes);
  void refresh_labels();

  // ---- robot_person.cpp ----
  void person_detected(double t, const Eigen::Vector2d& p);
  void observe_person_searching(double t, const Eigen::Vector2d& p);
  void hold_person_desk(int desk_id);
  void hold_desk_stops(const std::vector<reasoning::Place>& stops);
  void mark_person_desks();
  [[nodiscard]] Eigen::Vector2d snap_to_free(const Eigen::Vector2d& p) const;
  void estimate_route(double t, const PersonSighting& from, const PersonSighting& to);
  void predict_route(double t);
  void offer_question(double t, PendingQuestion q);
  [[nodiscard]] std::optional<int> pointed_desk(const Eigen::Vector2d& from, double yaw_rad) const;
  void person_intends(double t, int desk_id, const char* source);
  [[nodiscard]] bool intention_known(double t) const;
  void ensure_person_travel();
  void forget_kept_travel();  // drops kept times a map change could alter
  [[nodiscard]] std::vector<reasoning::DeskInfo> desk_infos() const;

  // ---- robot_navigation.cpp ----
  void decide(double t, RobotStepResult& result);
  bool plan_path_to(const Eigen::Vector2d& goal);
  void move(double t, double dt);
  void aim(double t, double dt);
  [[nodiscard]] bool path_blocked() const;
  void reached_goal(double t);

  // ---- the person's call (thesis 4.2, 4.3.1, 4.3.3) ----
  std::optional<PersonCall> call;
  void come_to_caller(double t, double dt);  // robot_navigation.cpp

  // ---- vanished frontiers (thesis 3.3.1 and 3.3.2, their ends; robot_person.cpp) ----
  std::vector<StoredEstimation> stored_estimations;
  // The unique prediction last written (or the one an answer selected), from reflected_from_s.
  std::optional<reasoning::PredictionCandidate> reflected_prediction;
  void store_estimation(const StoredEstimation& stored);
  void reestimate_vanished(double t);
  [[nodiscard]] bool restart_vanished_prediction(double t, const reasoning::Place& person,
                                                 const reasoning::TravelTimeOracle& travel);
  void settle_estimation(double t, const char* type, const reasoning::Place& origin,
                         const reasoning::Place& destination, double from_s, double to_s,
                         const std::vector<reasoning::RouteCandidate>& candidates,
                         nlohmann::json fields);
};

}  // namespace coseek::robot
