// The robot agent: construction, the fixed step and the state accessors (issue F). The parts of
// its work live in robot_sensing.cpp, robot_person.cpp and robot_navigation.cpp.

#include "coseek/robot/robot_agent.hpp"

#include <cmath>

#include "coseek/core/error.hpp"
#include "robot_agent_impl.hpp"

namespace coseek::robot {
namespace {

using Clock = std::chrono::steady_clock;

perception::MapPipelineOptions pipeline_options(const RobotOptions& o) {
  perception::MapPipelineOptions p;
  p.voxel_resolution_m = o.voxel_resolution_m;
  p.grid_resolution_m = o.grid_resolution_m;
  p.max_range_m = o.camera_max_range_m;
  p.depth_stride = o.depth_stride;
  p.filter.max_range_m = o.camera_max_range_m;
  p.use_scans = true;
  p.bounds_from_truth = false;
  p.grow_margin_m = 4.0;
  return p;
}

void validate(const RobotOptions& o) {
  if (!(o.speed_mps > 0.0) || !(o.turn_rate_rad_s > 0.0) || !(o.head_rate_rad_s > 0.0))
    throw Error("robot: speed, turn rate and head rate must be positive");
  if (!(o.laser_rate_hz > 0.0) || !(o.camera_rate_hz > 0.0) || !(o.decision_rate_hz > 0.0))
    throw Error("robot: sensor and decision rates must be positive");
  if (!(o.radius_m >= 0.0)) throw Error("robot: radius_m must not be negative");
  if (!(o.searched_fraction > 0.0 && o.searched_fraction <= 1.0))
    throw Error("robot: searched_fraction must lie in (0, 1]");
  if (o.depth_stride < 1) throw Error("robot: depth_stride must be at least 1");
  if (!(o.obstacle_min_z_m < o.obstacle_max_z_m))
    throw Error("robot: obstacle_min_z_m must lie below obstacle_max_z_m");
  if (!reasoning::make_question_policy(o.question_policy)) {
    std::string known;
    for (const std::string& n : reasoning::question_policy_names())
      known += (known.empty() ? "" : ", ") + n;
    throw Error("robot: unknown question_policy '" + o.question_policy + "' (known: " + known +
                ")");
  }
}

// The policy the robot asks by: its configured one where the condition lets it ask.
std::unique_ptr<reasoning::QuestionPolicy> question_policy(Condition condition,
                                                           const RobotOptions& o) {
  return robot_may_ask(condition) ? reasoning::make_question_policy(o.question_policy, o.questions)
                                  : reasoning::make_question_policy("never");
}

// planning's robot, camera and range fields come from the robot's own options and head.
reasoning::ActionPlanningOptions planning_options(const RobotOptions& o, const HeadOptions& head) {
  reasoning::ActionPlanningOptions p = o.planning;
  p.robot_speed_mps = o.speed_mps;
  p.robot_radius_m = o.radius_m;
  p.camera_height_m = head.mount_height_m;
  p.max_view_range_m = o.camera_max_range_m;
  return p;
}

}  // namespace

RobotAgent::Impl::Impl(const geometry::Pose2& start, Condition condition_in,
                       const RobotOptions& options_in, std::uint64_t seed_in, EventLog* log_in)
    : options((validate(options_in), options_in)),
      condition(condition_in),
      seed(seed_in),
      log(log_in),
      policy(question_policy(condition_in, options_in)),
      planning(planning_options(options_in, head)),
      pose(start),
      pipeline(pipeline_options(options_in)) {
  top_z.fill = std::numeric_limits<float>::quiet_NaN();
  // The first map: a room-sized box around the start; the grid grows as the laser reaches out.
  const Eigen::Vector2d m(6.0, 6.0);
  pipeline.set_bounds(start.position() - m, start.position() + m);
  tilt_rad = -0.35;
  path_taken.push_back(start.position());
}

void RobotAgent::Impl::event(double t, const std::string& type, const nlohmann::json& fields) {
  if (log != nullptr) log->add(t, "robot", type, fields);
}

RobotAgent::RobotAgent(const geometry::Pose2& start, Condition condition,
                       const RobotOptions& options, std::uint64_t seed, EventLog* log)
    : impl_(std::make_unique<Impl>(start, condition, options, seed, log)) {}
RobotAgent::~RobotAgent() = default;
RobotAgent::RobotAgent(RobotAgent&&) noexcept = default;
RobotAgent& RobotAgent::operator=(RobotAgent&&) noexcept = default;

RobotStepResult RobotAgent::step(double time_s, double dt_s, RobotSensors& sensors) {
  Impl& m = *impl_;
  RobotStepResult result;
  if (const std::optional<geometry::Pose2> localised = sensors.base_pose(time_s))
    m.pose = *localised;
  // Sensors at their rates (a small epsilon keeps 0.1 s steps on a 10 Hz laser exact).
  constexpr double kEps = 1e-9;
  if (time_s + kEps >= m.next_laser_s) {
    m.sense_laser(time_s, sensors);
    m.next_laser_s += 1.0 / m.options.laser_rate_hz;
    if (m.next_laser_s < time_s) m.next_laser_s = time_s + 1.0 / m.options.laser_rate_hz;
  }
  if (time_s + kEps >= m.next_camera_s) {
    m.sense_camera(time_s, sensors, result);
    m.next_camera_s += 1.0 / m.options.camera_rate_hz;
    if (m.next_camera_s < time_s) m.next_camera_s = time_s + 1.0 / m.options.camera_rate_hz;
  }
  const auto t0 = Clock::now();
  // Prediction runs inside decide() and counts as reasoning: navigation gets the rest, so that
  // the stages add up.
  const double reasoning_before_s = m.timing.reasoning_s;
  if (!m.talking && m.call) {
    m.come_to_caller(time_s, dt_s);  // thesis 4.2: called, the robot stops what it does
  } else if (!m.talking) {
    if (m.path_blocked()) {
      m.decide_now = true;
      m.decide_reason = DecisionTrigger::kPathBlocked;
      ++m.counters.replans;
    }
    if (m.decide_now || time_s + kEps >= m.next_decision_s) m.decide(time_s, result);
    m.move(time_s, dt_s);
  }
  m.aim(time_s, dt_s);
  m.timing.navigation_s += seconds_since(t0) - (m.timing.reasoning_s - reasoning_before_s);
  return result;
}

void RobotAgent::set_talking(bool talking) {
  impl_->talking = talking;
  if (talking) impl_->activity = RobotActivity::kTalking;
}

void RobotAgent::told_target_found(const Eigen::Vector3d& position, double time_s) {
  impl_->found_targets.push_back(position);
  bool known = false;
  for (const auto& p : impl_->reported_targets) known = known || (p - position).norm() < 0.3;
  if (!known) impl_->reported_targets.push_back(position);
  impl_->event(time_s, "told-target-found",
               {{"position_m", {position.x(), position.y(), position.z()}}});
}

geometry::Pose2 RobotAgent::pose() const { return impl_->pose; }
double RobotAgent::pan_rad() const { return impl_->pan_rad; }
double RobotAgent::tilt_rad() const { return impl_->tilt_rad; }
double RobotAgent::distance_m() const { return impl_->distance_m; }
const mapping::OccupancyGrid& RobotAgent::occupancy() const { return impl_->pipeline.occupancy(); }
const mapping::VoxelMap& RobotAgent::voxel_map() const { return impl_->pipeline.voxel_map(); }
const mapping::LabelMap& RobotAgent::label_map() const {
  impl_->refresh_labels();
  return impl_->labels;
}
const std::vector<perception::Desk>& RobotAgent::desks() const { return impl_->desks; }
const RobotCounters& RobotAgent::counters() const { return impl_->counters; }
const RobotTiming& RobotAgent::timing() const { return impl_->timing; }
const RobotOptions& RobotAgent::options() const { return impl_->options; }

RobotActivity RobotAgent::activity() const { return impl_->activity; }

const char* to_string(RobotActivity activity) {
  switch (activity) {
    case RobotActivity::kIdle:
      return "idle";
    case RobotActivity::kExploringFrontier:
      return "exploring-frontier";
    case RobotActivity::kGoingToDesk:
      return "going-to-desk";
    case RobotActivity::kViewingDesk:
      return "viewing-desk";
    case RobotActivity::kApproachingPerson:
      return "approaching-person";
    case RobotActivity::kTalking:
      return "talking";
  }
  return "idle";
}

const char* to_string(CallState state) {
  switch (state) {
    case CallState::kNone:
      return "none";
    case CallState::kComing:
      return "coming";
    case CallState::kFacing:
      return "facing";
    case CallState::kGaveUp:
      return "gave-up";
  }
  return "none";
}

const char* to_string(QuestionTopic topic) {
  return topic == QuestionTopic::kEstimation ? "estimation" : "prediction";
}

const char* to_string(DecisionTrigger trigger) {
  switch (trigger) {
    case DecisionTrigger::kStart:
      return "start";
    case DecisionTrigger::kPeriodic:
      return "periodic";
    case DecisionTrigger::kPathBlocked:
      return "path-blocked";
    case DecisionTrigger::kViewpointReached:
      return "viewpoint-reached";
    case DecisionTrigger::kPersonSeenAgain:
      return "person-seen-again";
    case DecisionTrigger::kPersonSeenSearching:
      return "person-seen-searching";
    case DecisionTrigger::kQuestionPlanned:
      return "question-planned";
    case DecisionTrigger::kQuestionDropped:
      return "question-dropped";
    case DecisionTrigger::kAnswerHeard:
      return "answer-heard";
    case DecisionTrigger::kPersonIntention:
      return "person-intention";
    case DecisionTrigger::kDeskSearched:
      return "desk-searched";
    case DecisionTrigger::kPersonCalled:
      return "person-called";
  }
  return "periodic";
}

}  // namespace coseek::robot
