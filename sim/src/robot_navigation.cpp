// The robot's decisions and motion (thesis 3.4): plan_action at the decision rate and on events,
// travel-time paths on its own inflated grid, replanning when the map shows the path blocked,
// base motion under speed and turn-rate limits, head pan/tilt toward the chosen view, dwelling at
// desk viewpoints, approaching the person to ask.

#include <algorithm>
#include <cmath>
#include <deque>

#include "coseek/geometry/angles.hpp"
#include "coseek/geometry/grid_ray.hpp"
#include "coseek/sim/tour.hpp"
#include "robot_agent_impl.hpp"

namespace coseek::sim {
namespace {

using Clock = std::chrono::steady_clock;
using geometry::Cell;
using nlohmann::json;

constexpr double kDriveTiltRad = -0.35;   // looking ahead while driving (sim::MotionOptions)
constexpr double kTurnInPlaceRad = 0.35;  // larger heading errors turn in place first
constexpr double kWaypointReachedM = 0.05;
constexpr double kPersonEyeHeightM = 1.2;  // aim between head and chest
// thesis 3.3.2 predicts from the last sighting; at most every 2 s (the person walks about 2 m): a
// prediction marches a field per desk and frontier, the run's largest cost at 1 Hz.
constexpr double kPredictionIntervalS = 2.0;

json reason_json(const reasoning::Reason& r) {
  json j = {{"rule", r.rule}, {"thesis", r.thesis_section}, {"detail", r.detail}};
  if (r.value) j["value"] = *r.value;
  if (r.threshold) j["threshold"] = *r.threshold;
  return j;
}

double clamp_step(double value, double max_step) { return std::clamp(value, -max_step, max_step); }

}  // namespace

bool RobotAgent::Impl::path_blocked() const {
  if (path.empty() || path_index >= path.size() || grid.size() == 0) return false;
  for (const auto& [segment, index] : path_cells) {
    // Segment k leads to path[k]; the ones behind the robot no longer matter.
    if (segment < path_index) continue;
    const Cell c = grid.cell_at(index);
    // The robot's own cell may lie in the inflation of an obstacle seen next to it.
    if ((grid.center_of(c) - pose.position()).norm() < 2.0 * grid.resolution) continue;
    if (!robot_speeds.passable(c)) return true;
  }
  return false;
}

bool RobotAgent::Impl::plan_path_to(const Eigen::Vector2d& goal) {
  path.clear();
  path_index = 0;
  path_cells.clear();
  path_grazed.clear();
  if (grid.size() == 0) return false;
  Eigen::Vector2d start = pose.position();
  std::vector<Eigen::Vector2d> prefix;
  // Inside an inflated obstacle (one seen close by): first to the nearest passable cell.
  const auto sc = grid.cell_in_grid(start);
  if (!sc) return false;
  if (!robot_speeds.passable(*sc)) {
    const int r = static_cast<int>(std::ceil(0.6 / grid.resolution));
    double best = std::numeric_limits<double>::infinity();
    std::optional<Cell> pick;
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        const Cell c{sc->x + dx, sc->y + dy};
        if (!robot_speeds.passable(c)) continue;
        const double d = std::hypot(dx, dy);
        if (d < best) {
          best = d;
          pick = c;
        }
      }
    if (!pick) return false;
    start = grid.center_of(*pick);
    prefix.push_back(start);
  }
  geometry::FieldSources src;
  src.points.push_back(goal);
  geometry::TravelTimeOptions to;
  to.stop_at_cells.push_back(grid.cell_of(start));
  to.crop_to_passable = true;  // solved once per plan, never updated
  const geometry::TravelTimeField field(robot_speeds, src, to);
  const auto p = field.path_from(start);
  if (!p) return false;
  path = prefix;
  path.insert(path.end(), p->begin(), p->end());
  // move() skips waypoints within kWaypointReachedM of the robot and drives straight to the next
  // one: drop them here, so that the segments checked below are the ones it drives (else the
  // straight line to the next waypoint can cut a blocked corner no planned segment crosses, and
  // the same plan is blocked again at every step).
  std::size_t skip = 0;
  while (skip + 1 < path.size() && (path[skip] - pose.position()).norm() < kWaypointReachedM)
    ++skip;
  path.erase(path.begin(), path.begin() + static_cast<std::ptrdiff_t>(skip));
  path_index = 0;
  at_goal = false;
  path_cells.clear();
  path_grazed.clear();
  Eigen::Vector2d a = pose.position();
  for (std::size_t k = 0; k < path.size(); ++k) {
    for (const Cell& c : geometry::cells_on_segment(grid, a, path[k])) {
      if (!grid.contains(c)) continue;
      if (robot_speeds.passable(c))
        path_cells.emplace_back(k, grid.index(c));
      else
        path_grazed.push_back(grid.index(c));
    }
    a = path[k];
  }
  std::sort(path_grazed.begin(), path_grazed.end());
  return true;
}

void RobotAgent::Impl::reached_goal(double t) {
  at_goal = true;
  path.clear();
  path_index = 0;
  if (activity == Activity::kApproachingPerson) return;
  if (!action) return;
  reasoning::record_reached(history, *action);
  event(t, "viewpoint-reached",
        {{"kind", reasoning::to_string(action->kind)},
         {"target", action->target_id},
         {"position_m", {pose.x, pose.y}}});
  if (action->kind == reasoning::ActionKind::kObjectExploration) {
    activity = Activity::kViewingDesk;
    dwell_until_s = t + options.viewpoint_dwell_s;
  } else {
    // The laser's blind sector is behind: face the frontier, then decide again.
    face_yaw_rad = action->yaw_rad;
  }
}

void RobotAgent::Impl::decide(double t, RobotStepResult& result) {
  // A path found blocked again right after a path-blocked replan, the robot not having moved,
  // waits for the periodic decision: the same map gives the same plan.
  if (decide_now && decide_reason == "path-blocked" && blocked_replan_at &&
      (pose.position() - *blocked_replan_at).norm() < 1e-9 && t + 1e-9 < next_decision_s) {
    decide_now = false;
    return;
  }
  blocked_replan_at.reset();
  if (decide_now && decide_reason == "path-blocked") blocked_replan_at = pose.position();
  const bool periodic = !decide_now;
  const std::string trigger = periodic ? "periodic" : decide_reason;
  decide_now = false;
  next_decision_s = t + 1.0 / options.decision_rate_hz;

  // thesis 3.3.2: prediction at the decision rate, from the last sighting while unseen.
  if (last_seen) {
    const bool in_view = t - last_seen->time_s <= 1.0 / options.camera_rate_hz + 1e-6;
    const double interval_s =
        in_view ? kPredictionIntervalS
                : std::max(kPredictionIntervalS, options.unseen_prediction_interval_s);
    if (t - last_prediction_s >= interval_s - 1e-6) predict_route(t);
  }

  const auto t0 = Clock::now();
  // A question waits: walk to the person (thesis 4.1: the robot approaches to ask).
  if (pending && robot_may_ask(condition) && last_seen) {
    activity = Activity::kApproachingPerson;
    const Eigen::Vector2d target = last_seen->position_m;
    if ((target - pose.position()).norm() > 0.8 * options.ask_distance_m) {
      plan_path_to(target);
    } else {
      path.clear();
    }
    event(t, "decision",
          {{"trigger", trigger},
           {"action", "approach-person"},
           {"person_m", {target.x(), target.y()}},
           {"reason",
            {{"rule", "approach-to-ask"},
             {"thesis", "4.1"},
             {"detail", "a question is waiting; the robot walks to within ask distance"},
             {"threshold", options.ask_distance_m}}}});
    result.decision_wall_ms = 1e3 * std::chrono::duration<double>(Clock::now() - t0).count();
    ++counters.decisions;
    return;
  }
  if (activity == Activity::kApproachingPerson) activity = Activity::kIdle;

  // Dwelling at a desk viewpoint: periodic decisions wait; at the timeout the attempt counts.
  if (activity == Activity::kViewingDesk && action) {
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
  reasoning::PlannedAction next = reasoning::plan_action(input, planning);
  ++counters.decisions;
  const bool same = action && next.kind == action->kind && next.target_id == action->target_id &&
                    next.kind != reasoning::ActionKind::kNone && !path.empty() && !at_goal &&
                    trigger != "path-blocked";
  json fields = {{"trigger", trigger},
                 {"action", reasoning::to_string(next.kind)},
                 {"target", next.target_id},
                 {"position_m", {next.position_m.x(), next.position_m.y()}},
                 {"yaw_rad", next.yaw_rad},
                 {"tilt_rad", next.tilt_rad},
                 {"travel_time_s", next.travel_time_s},
                 {"kept", same},
                 {"reason", reason_json(next.reason)}};
  if (!same) {
    face_yaw_rad.reset();
    action = next;
    at_goal = false;
    if (next.kind == reasoning::ActionKind::kNone) {
      path.clear();
      activity = Activity::kIdle;
    } else {
      activity = next.kind == reasoning::ActionKind::kObjectExploration
                     ? Activity::kGoingToDesk
                     : Activity::kExploringFrontier;
      if (!plan_path_to(next.position_m)) {
        fields["path"] = "none";
        activity = Activity::kIdle;
      }
      if ((next.position_m - pose.position()).norm() < kWaypointReachedM) reached_goal(t);
    }
  }
  event(t, "decision", fields);
  result.decision_wall_ms = 1e3 * std::chrono::duration<double>(Clock::now() - t0).count();
}

void RobotAgent::Impl::move(double t, double dt) {
  if (face_yaw_rad) {
    const double err = geometry::angle_difference(*face_yaw_rad, pose.yaw);
    pose.yaw = geometry::wrap_angle(pose.yaw + clamp_step(err, options.turn_rate_rad_s * dt));
    if (std::abs(err) <= options.turn_rate_rad_s * dt) {
      face_yaw_rad.reset();
      decide_now = true;
      decide_reason = "viewpoint-reached";
    }
    return;
  }
  if (path.empty() || path_index >= path.size()) {
    // Nothing to do: turn slowly to look around.
    if (activity == Activity::kIdle) pose.yaw = geometry::wrap_angle(pose.yaw + 0.3 * dt);
    return;
  }
  if (activity == Activity::kApproachingPerson && last_seen &&
      (last_seen->position_m - pose.position()).norm() <= 0.8 * options.ask_distance_m) {
    path.clear();
    return;
  }
  double budget = options.speed_mps * dt;
  double turn_budget = options.turn_rate_rad_s * dt;
  while (budget > 0.0 && path_index < path.size()) {
    const Eigen::Vector2d wp = path[path_index];
    const Eigen::Vector2d d = wp - pose.position();
    const double dist = d.norm();
    if (dist < kWaypointReachedM) {
      ++path_index;
      continue;
    }
    const double heading = std::atan2(d.y(), d.x());
    const double err = geometry::angle_difference(heading, pose.yaw);
    const double turn = clamp_step(err, turn_budget);
    pose.yaw = geometry::wrap_angle(pose.yaw + turn);
    turn_budget -= std::abs(turn);
    if (std::abs(err) - std::abs(turn) > kTurnInPlaceRad) break;  // still turning in place
    const double step = std::min(budget, dist);
    const Eigen::Vector2d next = pose.position() + step * d / dist;
    const auto c = grid.cell_in_grid(next);
    const auto here = grid.cell_in_grid(pose.position());
    // Never into a cell the inflated map blocks (unless already inside one and leaving it).
    const bool grazed =
        c && std::binary_search(path_grazed.begin(), path_grazed.end(), grid.index(*c));
    if (!c || (!robot_speeds.passable(*c) && !grazed && here && robot_speeds.passable(*here))) {
      decide_now = true;
      decide_reason = "path-blocked";
      ++counters.replans;
      path.clear();
      break;
    }
    pose.x = next.x();
    pose.y = next.y();
    distance_m += step;
    budget -= step;
  }
  if ((pose.position() - path_taken.back()).norm() >= 0.1) path_taken.push_back(pose.position());
  if (path_index >= path.size() && !path.empty()) reached_goal(t);
}

void RobotAgent::Impl::aim(double t, double dt) {
  double want_pan = 0.0, want_tilt = kDriveTiltRad;
  const bool near_person = talking || activity == Activity::kApproachingPerson || asked;
  if (near_person && last_seen) {
    aim_head(pose, {last_seen->position_m.x(), last_seen->position_m.y(), kPersonEyeHeightM}, head,
             want_pan, want_tilt);
  } else if (action && action->kind == reasoning::ActionKind::kObjectExploration &&
             (at_goal || (action->position_m - pose.position()).norm() < 1.5)) {
    want_pan = geometry::wrap_angle(action->yaw_rad - pose.yaw);
    want_tilt = action->tilt_rad;
  } else if (activity == Activity::kExploringFrontier || activity == Activity::kIdle) {
    // A slow sweep while exploring: desks beside the path come into view.
    want_pan = 0.7 * std::sin(2.0 * geometry::kPi * t / 8.0);
  }
  want_pan = std::clamp(want_pan, -head.max_pan_rad, head.max_pan_rad);
  want_tilt = std::clamp(want_tilt, head.min_tilt_rad, head.max_tilt_rad);
  const double step = options.head_rate_rad_s * dt;
  pan_rad += clamp_step(want_pan - pan_rad, step);
  tilt_rad += clamp_step(want_tilt - tilt_rad, step);
}

}  // namespace coseek::sim
