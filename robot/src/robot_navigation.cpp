// The robot's decisions and motion (thesis 3.4): plan_action at the decision rate and on events,
// travel-time paths on its own inflated grid, replanning when the map shows the path blocked,
// base motion under speed and turn-rate limits, head pan/tilt toward the chosen view, dwelling at
// desk viewpoints, approaching the person to ask.

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "coseek/geometry/angles.hpp"
#include "robot_agent_impl.hpp"
#include "robot_json.hpp"

namespace coseek::robot {
namespace {

using Clock = std::chrono::steady_clock;
using geometry::Cell;
using nlohmann::json;

constexpr double kDriveTiltRad =
    -0.35;  // looking ahead while driving (the recorder's tours use the same)
constexpr double kPersonEyeHeightM = 1.2;  // aim between head and chest
// thesis 3.3.2 predicts from the last sighting; at most every 2 s (the person walks about 2 m): a
// prediction marches a field per desk and frontier, the run's largest cost at 1 Hz.
constexpr double kPredictionIntervalS = 2.0;

double clamp_step(double value, double max_step) { return std::clamp(value, -max_step, max_step); }

}  // namespace

bool RobotAgent::Impl::path_blocked() const {
  return route.blocked(grid, robot_speeds, pose.position());
}

bool RobotAgent::Impl::plan_path_to(const Eigen::Vector2d& goal) {
  if (!route.plan(grid, robot_speeds, pose.position(), goal)) return false;
  at_goal = false;
  return true;
}

void RobotAgent::Impl::reached_goal(double t) {
  at_goal = true;
  route.clear();
  if (activity == RobotActivity::kApproachingPerson) return;
  if (!action) return;
  reasoning::record_reached(history, *action);
  event(t, "viewpoint-reached",
        {{"kind", reasoning::to_string(action->kind)},
         {"target", action->target_id},
         {"position_m", {pose.x, pose.y}}});
  if (action->kind == reasoning::ActionKind::kObjectExploration) {
    activity = RobotActivity::kViewingDesk;
    dwell_until_s = t + options.viewpoint_dwell_s;
  } else {
    // The laser's blind sector is behind: face the frontier, then decide again.
    face_yaw_rad = action->yaw_rad;
  }
}

void RobotAgent::Impl::decide(double t, RobotStepResult& result) {
  // A path found blocked again right after a path-blocked replan, the robot not having moved,
  // waits for the periodic decision: the same map gives the same plan.
  if (decide_now && decide_reason == DecisionTrigger::kPathBlocked && blocked_replan_at &&
      (pose.position() - *blocked_replan_at).norm() < 1e-9 && t + 1e-9 < next_decision_s) {
    decide_now = false;
    return;
  }
  blocked_replan_at.reset();
  if (decide_now && decide_reason == DecisionTrigger::kPathBlocked)
    blocked_replan_at = pose.position();
  const bool periodic = !decide_now;
  const DecisionTrigger trigger = periodic ? DecisionTrigger::kPeriodic : decide_reason;
  decide_now = false;
  next_decision_s = t + 1.0 / options.decision_rate_hz;

  // thesis 3.3.2: prediction at the decision rate, from the last sighting while unseen.
  if (person_track.last()) {
    const bool in_view = person_track.seen_within(t, 1.0 / options.camera_rate_hz);
    const double interval_s =
        in_view ? kPredictionIntervalS
                : std::max(kPredictionIntervalS, options.unseen_prediction_interval_s);
    if (t - last_prediction_s >= interval_s - 1e-6) predict_route(t);
  }

  const auto t0 = Clock::now();
  // A question waits: walk to the person (thesis 4.1: the robot approaches to ask).
  if (dialogue.pending && robot_may_ask(condition) && person_track.last()) {
    activity = RobotActivity::kApproachingPerson;
    const Eigen::Vector2d target = person_track.last()->position_m;
    if ((target - pose.position()).norm() > 0.8 * options.ask_distance_m) {
      plan_path_to(target);
    } else {
      route.clear();
    }
    event(t, "decision",
          {{"trigger", to_string(trigger)},
           {"action", "approach-person"},
           {"person_m", {target.x(), target.y()}},
           {"reason",
            {{"rule", "approach-to-ask"},
             {"thesis", "4.1"},
             {"detail", "a question is waiting; the robot walks to within ask distance"},
             {"threshold", options.ask_distance_m}}}});
    result.decision_wall_ms = 1e3 * seconds_since(t0);
    ++counters.decisions;
    return;
  }
  if (activity == RobotActivity::kApproachingPerson) activity = RobotActivity::kIdle;

  // Dwelling at a desk viewpoint: periodic decisions wait; at the timeout the attempt counts.
  if (activity == RobotActivity::kViewingDesk && action) {
    DeskRecord& rec = desk_records[action->target_id];
    if (!rec.searched && t < dwell_until_s && periodic) return;
    if (!rec.searched && t >= dwell_until_s) {
      ++rec.view_attempts;
      if (rec.view_attempts >= options.desk_view_attempts && !rec.abandoned) {
        rec.abandoned = true;
        labels_dirty = true;
        event(t, "desk-left",
              {{"desk", action->target_id},
               {"seen_fraction", rec.cells ? static_cast<double>(rec.seen) / rec.cells : 0.0},
               {"ring_in_view", rec.ring_in_view},
               {"reason",
                {{"rule", "view-attempts"},
                 {"detail", "viewpoints did not see enough more of the desk"},
                 {"value", rec.view_attempts},
                 {"threshold", options.desk_view_attempts}}}});
      }
    }
  }

  refresh_labels();
  reasoning::PlanningInput input;
  input.map = &labels;
  input.frontiers = pipeline.frontiers().frontiers();
  input.robot_m = pose.position();
  input.speeds = &robot_speeds;  // the same inflated map of the same states as labels
  input.viewpoint_cache = &viewpoint_cache;
  // The body against the voxel map for viewpoints and frontier goals: the inflated map blocks
  // every cell where it collides (docs/robot_agent.md, "Body"); this keeps the goals exact.
  if (!body_check) {
    mapping::VoxelBodyOptions bo;
    bo.radius_m = options.body_radius_m;
    bo.bottom_z_m = options.obstacle_min_z_m;
    bo.top_z_m = options.body_height_m;
    body_check = std::make_unique<mapping::VoxelBodyChecker>(pipeline.voxel_map(), bo);
  }
  input.footprint = body_check.get();
  reasoning::PlannedAction next = reasoning::plan_action(input, planning);
  ++counters.decisions;
  const bool same = action && next.kind == action->kind && next.target_id == action->target_id &&
                    next.kind != reasoning::ActionKind::kNone && !route.empty() && !at_goal &&
                    trigger != DecisionTrigger::kPathBlocked;
  json fields = {{"trigger", to_string(trigger)},
                 {"action", reasoning::to_string(next.kind)},
                 {"target", next.target_id},
                 {"position_m", {next.position_m.x(), next.position_m.y()}},
                 {"yaw_rad", next.yaw_rad},
                 {"tilt_rad", next.tilt_rad},
                 {"travel_time_s", next.travel_time_s},
                 {"kept", same},
                 {"reason", reason_json(next.reason, /*with_candidates=*/false)}};
  if (!same) {
    face_yaw_rad.reset();
    action = next;
    at_goal = false;
    if (next.kind == reasoning::ActionKind::kNone) {
      route.clear();
      activity = RobotActivity::kIdle;
    } else {
      activity = next.kind == reasoning::ActionKind::kObjectExploration
                     ? RobotActivity::kGoingToDesk
                     : RobotActivity::kExploringFrontier;
      if (!plan_path_to(next.position_m)) {
        fields["path"] = "none";
        activity = RobotActivity::kIdle;
      }
      if ((next.position_m - pose.position()).norm() < PathFollower::kWaypointReachedM)
        reached_goal(t);
    }
  }
  event(t, "decision", fields);
  result.decision_wall_ms = 1e3 * seconds_since(t0);
}

void RobotAgent::Impl::move(double t, double dt) {
  if (face_yaw_rad) {
    const double err = geometry::angle_difference(*face_yaw_rad, pose.yaw);
    pose.yaw = geometry::wrap_angle(pose.yaw + clamp_step(err, options.turn_rate_rad_s * dt));
    if (std::abs(err) <= options.turn_rate_rad_s * dt) {
      face_yaw_rad.reset();
      decide_now = true;
      decide_reason = DecisionTrigger::kViewpointReached;
    }
    return;
  }
  if (!route.active()) {
    // Nothing to do: turn slowly to look around.
    if (activity == RobotActivity::kIdle) pose.yaw = geometry::wrap_angle(pose.yaw + 0.3 * dt);
    return;
  }
  if (activity == RobotActivity::kApproachingPerson && person_track.last() &&
      (person_track.last()->position_m - pose.position()).norm() <= 0.8 * options.ask_distance_m) {
    route.clear();
    return;
  }
  if (route.drive(pose, distance_m, options.speed_mps * dt, options.turn_rate_rad_s * dt, grid,
                  robot_speeds)) {
    decide_now = true;
    decide_reason = DecisionTrigger::kPathBlocked;
    ++counters.replans;
  }
  if ((pose.position() - path_taken.back()).norm() >= 0.1) path_taken.push_back(pose.position());
  if (route.finished()) reached_goal(t);
}

void RobotAgent::Impl::aim(double t, double dt) {
  double want_pan = 0.0, want_tilt = kDriveTiltRad;
  const bool near_person =
      talking || activity == RobotActivity::kApproachingPerson || dialogue.asked;
  if (near_person && person_track.last()) {
    aim_head(pose,
             {person_track.last()->position_m.x(), person_track.last()->position_m.y(),
              kPersonEyeHeightM},
             head, want_pan, want_tilt);
  } else if (action && action->kind == reasoning::ActionKind::kObjectExploration &&
             (at_goal || (action->position_m - pose.position()).norm() < 1.5)) {
    want_pan = geometry::wrap_angle(action->yaw_rad - pose.yaw);
    want_tilt = action->tilt_rad;
  } else if (activity == RobotActivity::kExploringFrontier || activity == RobotActivity::kIdle) {
    // A slow sweep while exploring: desks beside the path come into view.
    want_pan = 0.7 * std::sin(2.0 * geometry::kPi * t / 8.0);
  }
  want_pan = std::clamp(want_pan, -head.max_pan_rad, head.max_pan_rad);
  want_tilt = std::clamp(want_tilt, head.min_tilt_rad, head.max_tilt_rad);
  const double step = options.head_rate_rad_s * dt;
  pan_rad += clamp_step(want_pan - pan_rad, step);
  tilt_rad += clamp_step(want_tilt - tilt_rad, step);
}

// thesis 4.2, 4.3.3: called by the person, the robot drives to it (the person waits where it
// called) until within 0.8 x ask_distance_m (the margin of the question approach), then turns the
// base to face it; after approach_timeout_s without getting there it gives up.
void RobotAgent::Impl::come_to_caller(double t, double dt) {
  PersonCall& c = *call;
  if (c.state != CallState::kComing) return;  // there, or given up: waits for the question
  const double waited_s = t - c.called_s;
  const double distance = (c.person_m - pose.position()).norm();
  if (waited_s > options.approach_timeout_s) {
    route.clear();
    c.state = CallState::kGaveUp;
    event(t, "call-given-up",
          {{"person_m", {c.person_m.x(), c.person_m.y()}},
           {"distance_m", distance},
           {"reason",
            {{"rule", "approach-timeout"},
             {"thesis", "4.3.1"},
             {"detail", "the robot did not get to the person in time: it is asked from here"},
             {"value", waited_s},
             {"threshold", options.approach_timeout_s}}}});
    return;
  }
  if (distance > 0.8 * options.ask_distance_m) {
    if (!route.active() && t + 1e-9 >= c.next_plan_s) {
      // The person's body is an obstacle on the robot's inflated map: the goal is the cell within
      // 0.8 x ask_distance_m of the person that the robot reaches first (a field from the robot),
      // else the passable cell nearest to the person (a path to it may open as the map grows).
      std::optional<Cell> goal;
      if (grid.size() != 0) {
        geometry::FieldSources from;
        from.points.push_back(pose.position());
        geometry::TravelTimeOptions fo;
        fo.crop_to_passable = true;
        const geometry::TravelTimeField field(robot_speeds, from, fo);
        const Cell pc = grid.cell_of(c.person_m);
        const double reach = 0.8 * options.ask_distance_m / grid.resolution;
        const int r = static_cast<int>(std::ceil(options.ask_distance_m / grid.resolution));
        double best_time = std::numeric_limits<double>::infinity();
        double best_near = std::numeric_limits<double>::infinity();
        std::optional<Cell> nearest;
        for (int dy = -r; dy <= r; ++dy) {
          for (int dx = -r; dx <= r; ++dx) {
            const Cell cell{pc.x + dx, pc.y + dy};
            const double d = std::hypot(dx, dy);
            if (d > r || !robot_speeds.passable(cell)) continue;
            if (d < best_near) best_near = d, nearest = cell;
            const double time_s = field.time_at(cell);
            if (d <= reach && time_s < best_time) best_time = time_s, goal = cell;
          }
        }
        if (!goal) goal = nearest;
      }
      if (goal) plan_path_to(grid.center_of(*goal));
      c.next_plan_s = t + 1.0 / options.decision_rate_hz;
    }
    if (route.active()) {
      // A blocked path is planned again at once (the map changed under it).
      if (route.drive(pose, distance_m, options.speed_mps * dt, options.turn_rate_rad_s * dt, grid,
                      robot_speeds)) {
        route.clear();
        c.next_plan_s = t;
        ++counters.replans;
      }
      if ((pose.position() - path_taken.back()).norm() >= 0.1)
        path_taken.push_back(pose.position());
      if (route.finished()) route.clear();
    }
    // Still too far (a path that ends short of the person is tried again at the decision rate).
    if ((c.person_m - pose.position()).norm() > options.ask_distance_m || route.active()) return;
  }
  route.clear();
  const Eigen::Vector2d to = c.person_m - pose.position();
  const double err = geometry::angle_difference(std::atan2(to.y(), to.x()), pose.yaw);
  pose.yaw = geometry::wrap_angle(pose.yaw + clamp_step(err, options.turn_rate_rad_s * dt));
  if (std::abs(err) > options.turn_rate_rad_s * dt) return;
  c.state = CallState::kFacing;
  event(t, "caller-reached",
        {{"person_m", {c.person_m.x(), c.person_m.y()}},
         {"distance_m", (c.person_m - pose.position()).norm()},
         {"yaw_rad", pose.yaw},
         {"approach_s", waited_s}});
}

}  // namespace coseek::robot
