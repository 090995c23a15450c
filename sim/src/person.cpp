// The simulated person (issue F; the model is documented in docs/person_model.md): walking on
// travel-time paths over the true obstacles, sight through a raster of tall occluders, desk
// choice, searching, beliefs about the robot, answers and questions.

#include "coseek/sim/person.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/geometry/angles.hpp"
#include "coseek/geometry/grid_ray.hpp"
#include "coseek/geometry/pointing.hpp"
#include "coseek/geometry/travel_time_field.hpp"
#include "coseek/sim/primitives.hpp"

namespace coseek::sim {
namespace {

using geometry::Cell;
using geometry::Grid2;
using geometry::kInfiniteTime;
using geometry::kPi;
using Json = nlohmann::ordered_json;

constexpr double kNever = -std::numeric_limits<double>::infinity();

double round_mm(double v) { return std::round(v * 1000.0) / 1000.0; }
double round_cs(double v) { return std::round(v * 100.0) / 100.0; }
Json point_json(const Eigen::Vector2d& p) {
  return Json::array({round_mm(p.x()), round_mm(p.y())});
}

// Distance from p to a desk top's rectangle (0 inside), and the nearest point of the top.
double edge_distance(const Desk& d, const Eigen::Vector2d& p) {
  const double c = std::cos(d.yaw_rad), s = std::sin(d.yaw_rad);
  const Eigen::Vector2d q = p - d.center;
  const double ox = std::max(std::abs(c * q.x() + s * q.y()) - 0.5 * d.size_m.x(), 0.0);
  const double oy = std::max(std::abs(-s * q.x() + c * q.y()) - 0.5 * d.size_m.y(), 0.0);
  return std::hypot(ox, oy);
}

// The point of the desk top nearest to p, pulled `inset_m` into the top.
Eigen::Vector2d nearest_top_point(const Desk& d, const Eigen::Vector2d& p, double inset_m) {
  const double c = std::cos(d.yaw_rad), s = std::sin(d.yaw_rad);
  const Eigen::Vector2d q = p - d.center;
  const double hx = std::max(0.5 * d.size_m.x() - inset_m, 0.0);
  const double hy = std::max(0.5 * d.size_m.y() - inset_m, 0.0);
  const double lx = std::clamp(c * q.x() + s * q.y(), -hx, hx);
  const double ly = std::clamp(-s * q.x() + c * q.y(), -hy, hy);
  return d.center + Eigen::Vector2d(c * lx - s * ly, s * lx + c * ly);
}

enum class Mode { kIdle, kWalkToDesk, kSearching, kExploring, kApproachRobot, kDone };
enum class RobotBelief { kUnknown, kWillSearch, kSearched };

struct DeskState {
  bool known = false;
  bool searched = false;  // by the person
  bool unreachable = false;
  bool asked = false;  // "Have you searched there?" asked about it already
  RobotBelief robot = RobotBelief::kUnknown;
  double belief_until_s = std::numeric_limits<double>::infinity();  // forgotten then
  std::vector<std::size_t> spots;      // nav cells from which it can be searched
  std::vector<Eigen::Vector2d> marks;  // points of the top the person may see
};

struct SearchRecord {
  int desk_index = 0;
  double start_s = 0.0;
  double end_s = 0.0;
};

const char* question_name(const reasoning::PersonQuestion& q) {
  if (std::holds_alternative<reasoning::WhereWillYouSearch>(q)) return "where-will-you-search";
  if (std::holds_alternative<reasoning::WhereHaveYouSearched>(q)) return "where-have-you-searched";
  return "have-you-searched-there";
}

const char* question_name(const reasoning::Question& q) {
  if (std::holds_alternative<reasoning::WhereDidYouSearch>(q)) return "where-did-you-search";
  if (std::holds_alternative<reasoning::DidYouSearchHere>(q)) return "did-you-search-here";
  return "where-will-you-search-next";
}

}  // namespace

struct SimulatedPerson::Impl {
  Scene scene;
  std::vector<Target> targets;
  PersonOptions options;
  coseek::Rng rng;
  coseek::Rng attention_rng;  // noticing the robot's searches
  coseek::Rng memory_rng;     // how long a belief is kept
  PersonTraits traits;
  bool traits_to_log = false;  // logged at the first step
  EventLog* log = nullptr;
  bool may_ask = false;

  // Walking: inflated true obstacles, the cells reachable from the start.
  Grid2 nav_grid;
  std::vector<std::uint8_t> blocked;
  std::vector<std::uint8_t> reachable;
  geometry::SpeedMap speeds;  // what it plans on: the true obstacles, or those it has seen
  // Without the floor plan: the walking cells it has seen blocked, and the sight cells seen (or
  // hit by a ray) since it last learnt from them.
  std::vector<std::uint8_t> known_blocked;
  std::vector<std::size_t> fresh_sight;
  // Sight: tall occluders, and what the person has seen.
  Grid2 sight_grid;
  std::vector<geometry::Occupancy> occluders;
  std::vector<std::uint8_t> seen;
  std::optional<geometry::Pose2> seen_from;  // pose of the last seen-space update

  geometry::Pose2 pose;
  double distance_m = 0.0;
  std::vector<DeskState> desks;  // parallel to scene.desks
  std::vector<int> searched_ids;
  std::vector<SearchRecord> records;
  std::vector<bool> target_found;

  Mode mode = Mode::kIdle;
  int goal_desk = -1;  // index into scene.desks
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> path;
  std::size_t path_next = 0;
  double search_left_s = 0.0;
  double search_start_s = 0.0;
  bool talking = false;
  bool need_choice = true;
  double last_choice_s = kNever;

  double next_sight_s = 0.0;
  bool robot_in_view = false;
  double robot_last_seen_s = 0.0;   // they start together
  double robot_unseen_gap_s = 0.0;  // unseen time before the current sighting
  bool asked_where_since_sighting = false;
  double last_question_s = kNever;
  double last_dialogue_end_s = kNever;
  std::optional<int> asked_desk;
  int notice_desk = -1;  // the desk of the robot's visit it has drawn noticing for
  bool noticed = false;  // ... and whether it noticed
  double last_approach_s = kNever;
  double approach_walked_m = 0.0;

  std::vector<std::pair<double, Eigen::Vector2d>> history;  // position every second
  double next_history_s = 0.0;

  // ---- helpers ----
  void emit(double t, const char* type, const Json& fields) const {
    if (log != nullptr) log->add(std::round(t * 1000.0) / 1000.0, "person", type, fields);
  }
  [[nodiscard]] int desk_id(int index) const { return scene.desks[index].id; }
  [[nodiscard]] bool all_found() const {
    return std::all_of(target_found.begin(), target_found.end(), [](bool f) { return f; });
  }
  [[nodiscard]] bool occluded_cell(const Cell& c) const {
    return !sight_grid.contains(c) ||
           occluders[sight_grid.index(c)] == geometry::Occupancy::kOccupied;
  }
  // In the field of view, in range and with a line of sight from the eyes.
  [[nodiscard]] bool sees(const Eigen::Vector2d& p) const {
    const Eigen::Vector2d eye = pose.position();
    const double d = (p - eye).norm();
    if (d > options.view_range_m) return false;
    if (d > 1e-6) {
      const double off = geometry::angle_difference(geometry::bearing(eye, p), pose.yaw);
      if (std::abs(off) > 0.5 * geometry::deg_to_rad(options.fov_deg)) return false;
    }
    return geometry::line_of_sight(sight_grid, occluders, eye, p);
  }
  // Returns true when the belief changed.
  bool set_belief(int index, RobotBelief b, const char* source, double t) {
    DeskState& d = desks[index];
    if (static_cast<int>(d.robot) >= static_cast<int>(b)) return false;
    d.robot = b;
    if (options.memory_mean_s > 0.0) {
      d.belief_until_s = t - options.memory_mean_s * std::log(1.0 - coseek::uniform01(memory_rng));
    }
    emit(t, "person-belief",
         Json{{"desk", desk_id(index)},
              {"belief", b == RobotBelief::kSearched ? "robot-searched" : "robot-will-search"},
              {"source", source}});
    if (index == goal_desk && (mode == Mode::kWalkToDesk)) need_choice = true;
    return true;
  }

  void build(const Scene& s) {
    const ScenePrimitives prims = build_primitives(s, {});
    const Eigen::Vector2d pad = Eigen::Vector2d::Constant(1.0);
    nav_grid =
        Grid2::covering(s.min_corner() - pad, s.max_corner() + pad, options.nav_resolution_m);
    blocked = rasterize_obstacles(prims, nav_grid, 0.02, 1.9, options.body_radius_m);
    std::vector<geometry::Occupancy> occ(nav_grid.size(), geometry::Occupancy::kFree);
    for (std::size_t i = 0; i < occ.size(); ++i) {
      if (blocked[i]) occ[i] = geometry::Occupancy::kOccupied;
    }
    geometry::SpeedOptions so;
    so.nominal_speed_mps = options.speed_mps;
    speeds = geometry::SpeedMap(nav_grid, std::move(occ), so);
    const auto start = nav_grid.cell_in_grid(s.person_start.position());
    if (!start || blocked[nav_grid.index(*start)]) {
      throw Error("scene " + s.name + ": person_start (" + std::to_string(s.person_start.x) + ", " +
                  std::to_string(s.person_start.y) +
                  ") is not on free floor (obstacles inflated by the person's body radius " +
                  std::to_string(options.body_radius_m) + " m)");
    }
    const geometry::TravelTimeField from_start(speeds, {{s.person_start.position()}, {}});
    reachable.assign(nav_grid.size(), 0);
    for (std::size_t i = 0; i < nav_grid.size(); ++i) {
      reachable[i] = std::isfinite(from_start.time_at(nav_grid.cell_at(i))) ? 1 : 0;
    }
    if (!options.knows_floor_plan) {
      // It plans on what it has seen: at first every cell is open floor.
      known_blocked.assign(nav_grid.size(), 0);
      speeds = geometry::SpeedMap(
          nav_grid, std::vector<geometry::Occupancy>(nav_grid.size(), geometry::Occupancy::kFree),
          so);
    }

    // Occluders: walls and boxes reaching occluder_min_height_m, grown by 0.75 cell so that a
    // thin diagonal wall has no 8-connected gaps.
    ScenePrimitives tall;
    for (const BoxPrimitive& b : prims.boxes) {
      const ElementKind k = label_kind(b.label);
      if ((k == ElementKind::kWall || k == ElementKind::kBox) &&
          b.z_max() >= options.occluder_min_height_m) {
        tall.boxes.push_back(b);
      }
    }
    sight_grid =
        Grid2::covering(s.min_corner() - pad, s.max_corner() + pad, options.sight_resolution_m);
    const std::vector<std::uint8_t> mask =
        rasterize_obstacles(tall, sight_grid, -1.0, 100.0, 0.75 * options.sight_resolution_m);
    occluders.assign(sight_grid.size(), geometry::Occupancy::kFree);
    for (std::size_t i = 0; i < mask.size(); ++i) {
      if (mask[i]) occluders[i] = geometry::Occupancy::kOccupied;
    }
    seen.assign(sight_grid.size(), 0);

    // Desks: search spots (reachable, within search_distance_m of the top's edge, with a line of
    // sight to the top) and the points of the top the person can see.
    desks.assign(s.desks.size(), {});
    for (std::size_t k = 0; k < s.desks.size(); ++k) {
      const Desk& desk = s.desks[k];
      DeskState& st = desks[k];
      st.marks.push_back(desk.center);
      for (const auto& corner : desk.corners()) {
        st.marks.push_back(desk.center + 0.85 * (corner - desk.center));
      }
      const double reach = options.search_distance_m + desk.size_m.norm();
      const Cell lo = nav_grid.cell_of(desk.center - Eigen::Vector2d::Constant(reach));
      const Cell hi = nav_grid.cell_of(desk.center + Eigen::Vector2d::Constant(reach));
      for (int y = std::max(0, lo.y); y <= std::min(nav_grid.height - 1, hi.y); ++y) {
        for (int x = std::max(0, lo.x); x <= std::min(nav_grid.width - 1, hi.x); ++x) {
          const std::size_t i = nav_grid.index({x, y});
          if (!reachable[i]) continue;
          const Eigen::Vector2d p = nav_grid.center_of({x, y});
          if (edge_distance(desk, p) > options.search_distance_m) continue;
          if (!geometry::line_of_sight(sight_grid, occluders, p,
                                       nearest_top_point(desk, p, 0.05))) {
            continue;
          }
          st.spots.push_back(i);
        }
      }
      st.unreachable = st.spots.empty();
    }
  }

  // ---- perception ----
  void mark_seen(std::size_t i) {
    if (seen[i]) return;
    seen[i] = 1;
    if (!known_blocked.empty()) fresh_sight.push_back(i);
  }

  // Without the floor plan: the obstacles among the cells just seen join its walking map; a path
  // that now crosses one is planned again. Returns true when something new was learnt.
  bool learn_obstacles(double t) {
    if (known_blocked.empty()) return false;
    std::vector<geometry::SpeedMap::Change> changes;
    for (const std::size_t si : fresh_sight) {
      const auto c = nav_grid.cell_in_grid(sight_grid.center_of(sight_grid.cell_at(si)));
      if (!c) continue;
      const std::size_t i = nav_grid.index(*c);
      if (!blocked[i] || known_blocked[i]) continue;
      known_blocked[i] = 1;
      changes.push_back({*c, geometry::Occupancy::kOccupied});
    }
    fresh_sight.clear();
    if (changes.empty()) return false;
    speeds.apply(changes);
    if (path_crosses_known_obstacle()) replan(t, "obstacle-seen");
    return true;
  }

  // The rest of the path, sampled every half cell, runs through a cell it knows blocked.
  [[nodiscard]] bool path_crosses_known_obstacle() const {
    Eigen::Vector2d a = pose.position();
    const double step = 0.5 * nav_grid.resolution;
    for (std::size_t k = path_next; k < path.size(); ++k) {
      const Eigen::Vector2d b = path[k];
      const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
      for (int j = 1; j <= n; ++j) {
        const auto c = nav_grid.cell_in_grid(a + (b - a) * (static_cast<double>(j) / n));
        if (c && known_blocked[nav_grid.index(*c)]) return true;
      }
      a = b;
    }
    return false;
  }

  // A new path to the same goal on what it knows now (walking to a desk, exploring or
  // approaching the robot); a goal it cannot reach any more makes it choose again.
  void replan(double t, const char* reason) {
    if (mode != Mode::kWalkToDesk && mode != Mode::kExploring && mode != Mode::kApproachRobot) {
      return;
    }
    const geometry::TravelTimeField field(speeds, {{pose.position()}, {}});
    const auto c = nav_grid.cell_in_grid(goal);
    if (!c || !std::isfinite(field.time_at(*c))) {
      need_choice = true;
      emit(t, "person-replan",
           Json{{"reason", reason}, {"goal", point_json(goal)}, {"reachable", false}});
      return;
    }
    start_path(field, goal);
    emit(t, "person-replan",
         Json{{"reason", reason}, {"goal", point_json(goal)}, {"reachable", true}});
  }

  // Without the floor plan, walking into an obstacle it had not seen (hidden by a taller one, or
  // behind it): every blocked cell within its body radius of `p` becomes known.
  void bump_into(double t, const Eigen::Vector2d& p) {
    const double r = options.body_radius_m + nav_grid.resolution;
    const Cell lo = nav_grid.cell_of(p - Eigen::Vector2d::Constant(r));
    const Cell hi = nav_grid.cell_of(p + Eigen::Vector2d::Constant(r));
    std::vector<geometry::SpeedMap::Change> changes;
    for (int y = std::max(0, lo.y); y <= std::min(nav_grid.height - 1, hi.y); ++y) {
      for (int x = std::max(0, lo.x); x <= std::min(nav_grid.width - 1, hi.x); ++x) {
        const std::size_t i = nav_grid.index({x, y});
        if (!blocked[i] || known_blocked[i]) continue;
        known_blocked[i] = 1;
        changes.push_back({{x, y}, geometry::Occupancy::kOccupied});
      }
    }
    speeds.apply(changes);
    replan(t, "bumped");
  }

  // A belief about the robot is forgotten once its time is up (memory_mean_s).
  void forget_expired(double t) {
    if (options.memory_mean_s <= 0.0) return;
    for (std::size_t k = 0; k < desks.size(); ++k) {
      DeskState& d = desks[k];
      if (d.robot == RobotBelief::kUnknown || t < d.belief_until_s) continue;
      emit(t, "person-forgot",
           Json{{"desk", desk_id(static_cast<int>(k))},
                {"belief",
                 d.robot == RobotBelief::kSearched ? "robot-searched" : "robot-will-search"}});
      d.robot = RobotBelief::kUnknown;
      d.belief_until_s = std::numeric_limits<double>::infinity();
      if (mode == Mode::kExploring || mode == Mode::kIdle) need_choice = true;
    }
  }

  // Noticing the robot at a desk: one draw per visit (the robot looking at that desk from near
  // it while in view), with the probability of the person's attention.
  [[nodiscard]] bool notices_visit(double t, int desk_index) {
    if (desk_index != notice_desk) {
      notice_desk = desk_index;
      const double p = options.asking_raises_attention && may_ask
                           ? options.raised_notice_probability
                           : options.notice_probability;
      noticed = p >= 1.0 || (p > 0.0 && coseek::uniform01(attention_rng) < p);
      if (!noticed) emit(t, "person-missed-robot", Json{{"desk", desk_id(desk_index)}});
    }
    return noticed;
  }
  void mark_seen_disc(const Eigen::Vector2d& c, double r) {
    const Cell lo = sight_grid.cell_of(c - Eigen::Vector2d::Constant(r));
    const Cell hi = sight_grid.cell_of(c + Eigen::Vector2d::Constant(r));
    for (int y = std::max(0, lo.y); y <= std::min(sight_grid.height - 1, hi.y); ++y) {
      for (int x = std::max(0, lo.x); x <= std::min(sight_grid.width - 1, hi.x); ++x) {
        if ((sight_grid.center_of({x, y}) - c).norm() <= r) mark_seen(sight_grid.index({x, y}));
      }
    }
  }

  // Rays across the field of view, spaced so that neighbouring rays are at most a cell apart at
  // full range; each marks cells up to the first occluder.
  void mark_seen_fov() {
    const double res = sight_grid.resolution;
    const double fov = geometry::deg_to_rad(options.fov_deg);
    const int rays = std::max(2, static_cast<int>(std::ceil(fov * options.view_range_m / res)) + 1);
    const double step = 0.5 * res;
    const int samples = static_cast<int>(options.view_range_m / step);
    const Eigen::Vector2d eye = pose.position();
    for (int r = 0; r < rays; ++r) {
      const double a = pose.yaw - 0.5 * fov + fov * r / (rays - 1);
      const Eigen::Vector2d dir(std::cos(a), std::sin(a));
      for (int k = 0; k <= samples; ++k) {
        const Cell c = sight_grid.cell_of(eye + (k * step) * dir);
        if (occluded_cell(c)) {
          // The occluder itself is seen (a wall it looks at), though not the space behind it.
          if (!known_blocked.empty() && sight_grid.contains(c)) {
            fresh_sight.push_back(sight_grid.index(c));
          }
          break;
        }
        mark_seen(sight_grid.index(c));
      }
    }
  }

  void perceive(double t, const RobotAppearance& robot) {
    // Standing still with the same heading (searching, talking) sees nothing new of the room.
    if (!seen_from || seen_from->x != pose.x || seen_from->y != pose.y ||
        seen_from->yaw != pose.yaw) {
      mark_seen_disc(pose.position(), 0.5);
      mark_seen_fov();
      seen_from = pose;
      learn_obstacles(t);
    }
    for (std::size_t k = 0; k < desks.size(); ++k) {
      DeskState& d = desks[k];
      if (d.known) continue;
      for (const Eigen::Vector2d& m : d.marks) {
        if (!sees(m)) continue;
        d.known = true;
        emit(t, "person-saw-desk",
             Json{{"desk", scene.desks[k].id}, {"reachable", !d.unreachable}});
        if (mode == Mode::kExploring || mode == Mode::kIdle) need_choice = true;
        break;
      }
    }
    const bool in_view = sees(robot.pose.position());
    if (in_view && !robot_in_view) {
      robot_unseen_gap_s = t - robot_last_seen_s;
      asked_where_since_sighting = false;
    }
    robot_in_view = in_view;
    int visit = -1;  // the desk the robot is seen searching
    if (in_view && robot.looking_at_desk) {
      const auto it = std::find_if(scene.desks.begin(), scene.desks.end(),
                                   [&](const Desk& d) { return d.id == *robot.looking_at_desk; });
      if (it != scene.desks.end() &&
          edge_distance(*it, robot.pose.position()) <= options.saw_robot_at_desk_m) {
        visit = static_cast<int>(it - scene.desks.begin());
      }
    }
    if (visit < 0) notice_desk = -1;
    if (!in_view) return;
    robot_last_seen_s = t;
    if (visit >= 0 && notices_visit(t, visit)) {
      set_belief(visit, RobotBelief::kSearched, "saw", t);
    }
  }

  // ---- choice ----
  void start_path(const geometry::TravelTimeField& field, const Eigen::Vector2d& to) {
    auto p = field.path_from(to);
    path.clear();
    if (p) path.assign(p->rbegin(), p->rend());
    if (path.empty()) path.push_back(to);
    path_next = 0;
    goal = to;
  }

  void choose(double t) {
    need_choice = false;
    last_choice_s = t;
    path.clear();
    goal_desk = -1;
    if (all_found()) {
      mode = Mode::kDone;
      return;
    }
    const geometry::TravelTimeField field(speeds, {{pose.position()}, {}});
    // Best spot of each candidate desk by travel time.
    auto best_spot = [&](int k, double& time_s) {
      time_s = kInfiniteTime;
      std::size_t best = 0;
      for (std::size_t i : desks[k].spots) {
        const double tt = field.time_at(nav_grid.cell_at(i));
        if (tt < time_s) {
          time_s = tt;
          best = i;
        }
      }
      return best;
    };
    struct Cand {
      int desk;
      double time_s;
      std::size_t spot;
    };
    auto candidates = [&](auto&& admit) {
      std::vector<Cand> out;
      for (std::size_t k = 0; k < desks.size(); ++k) {
        const DeskState& d = desks[k];
        if (!d.known || d.searched || d.unreachable || !admit(d)) continue;
        double tt = 0;
        const std::size_t spot = best_spot(static_cast<int>(k), tt);
        if (std::isfinite(tt)) out.push_back({static_cast<int>(k), tt, spot});
      }
      std::sort(out.begin(), out.end(), [](const Cand& a, const Cand& b) {
        return a.time_s != b.time_s ? a.time_s < b.time_s : a.desk < b.desk;
      });
      return out;
    };
    auto go_to_desk = [&](const Cand& c, const char* reason) {
      goal_desk = c.desk;
      mode = Mode::kWalkToDesk;
      start_path(field, nav_grid.center_of(nav_grid.cell_at(c.spot)));
      emit(t, "person-chose-desk",
           Json{{"desk", desk_id(c.desk)},
                {"reason", reason},
                {"travel_time_s", round_cs(c.time_s)},
                {"goal", point_json(goal)}});
    };

    const std::vector<Cand> open =
        candidates([](const DeskState& d) { return d.robot == RobotBelief::kUnknown; });
    if (!open.empty()) {
      const double u = coseek::uniform01(rng);
      if (open.size() > 1 && u < options.other_choice_probability) {
        const std::size_t pick =
            1 + std::min(open.size() - 2,
                         static_cast<std::size_t>(coseek::uniform01(rng) * (open.size() - 1)));
        go_to_desk(open[pick], "random");
      } else {
        go_to_desk(open.front(), "nearest");
      }
      return;
    }
    // Explore: the nearest reachable cell the person has not seen.
    double best_t = kInfiniteTime;
    std::size_t best_i = 0;
    for (std::size_t i = 0; i < nav_grid.size(); ++i) {
      if (!reachable[i]) continue;
      const Eigen::Vector2d p = nav_grid.center_of(nav_grid.cell_at(i));
      const Cell sc = sight_grid.cell_of(p);
      if (!sight_grid.contains(sc) || seen[sight_grid.index(sc)]) continue;
      const double tt = field.time_at(nav_grid.cell_at(i));
      if (tt < best_t) {
        best_t = tt;
        best_i = i;
      }
    }
    if (std::isfinite(best_t)) {
      mode = Mode::kExploring;
      start_path(field, nav_grid.center_of(nav_grid.cell_at(best_i)));
      emit(t, "person-chose-desk",
           Json{{"desk", nullptr},
                {"reason", "explore"},
                {"travel_time_s", round_cs(best_t)},
                {"goal", point_json(goal)}});
      return;
    }
    // Everything seen and no open desk, but apples remain: check the desks the robot only said
    // it would search, then those the person believes it searched.
    std::vector<Cand> recheck =
        candidates([](const DeskState& d) { return d.robot == RobotBelief::kWillSearch; });
    if (recheck.empty()) recheck = candidates([](const DeskState&) { return true; });
    if (!recheck.empty()) {
      go_to_desk(recheck.front(), "recheck");
      return;
    }
    mode = Mode::kIdle;
  }

  // ---- motion ----
  // Walks up to speed * dt along the path, stopping early at a corner.
  void walk(double t, double dt) {
    double budget = options.speed_mps * dt;
    while (budget > 1e-12 && path_next < path.size()) {
      const Eigen::Vector2d p = pose.position();
      const Eigen::Vector2d d = path[path_next] - p;
      const double len = d.norm();
      if (len < 1e-9) {
        ++path_next;
        continue;
      }
      const double move = std::min(budget, len);
      const Eigen::Vector2d q = p + d * (move / len);
      if (!known_blocked.empty()) {
        const auto c = nav_grid.cell_in_grid(q);
        if (c && blocked[nav_grid.index(*c)] && !known_blocked[nav_grid.index(*c)]) {
          bump_into(t, q);
          return;
        }
      }
      pose.x = q.x();
      pose.y = q.y();
      pose.yaw = std::atan2(d.y(), d.x());
      distance_m += move;
      budget -= move;
      if (move >= len - 1e-12) {
        // A step ends at a corner of the path (turning there), so every step is straight and
        // the distance walked is the sum of the step displacements.
        ++path_next;
        break;
      }
    }
  }

  [[nodiscard]] bool arrived() const { return path_next >= path.size(); }

  void finish_search(double t, PersonStepResult& out) {
    const int k = goal_desk;
    desks[k].searched = true;
    searched_ids.push_back(desk_id(k));
    records.push_back({k, search_start_s, t});
    out.searched_desks.push_back(desk_id(k));
    emit(t, "person-search-end", Json{{"desk", desk_id(k)}});
    for (std::size_t i = 0; i < targets.size(); ++i) {
      if (target_found[i] || targets[i].desk_id != desk_id(k)) continue;
      target_found[i] = true;
      out.found_targets.push_back(i);
      emit(t, "person-found-target", Json{{"target", i}, {"desk", desk_id(k)}});
    }
    goal_desk = -1;
    mode = all_found() ? Mode::kDone : Mode::kIdle;
    need_choice = true;
  }

  // ---- walking toward the robot to ask ----
  // What it would ask now, if anything (want_to_ask's rules, without its side effects).
  [[nodiscard]] const char* would_ask() const {
    if (robot_unseen_gap_s >= options.long_unseen_s && !asked_where_since_sighting) {
      return "robot-long-unseen";
    }
    if (goal_desk >= 0 && mode == Mode::kWalkToDesk &&
        desks[goal_desk].robot == RobotBelief::kUnknown && !desks[goal_desk].asked) {
      return "next-desk-uncertain";
    }
    if (mode == Mode::kExploring || mode == Mode::kIdle) return "exploring";
    return nullptr;
  }

  // At a sight update: a person who may ask, wants to, and sees the robot beyond attention range
  // walks toward it when the walk fits its detour trait (thesis 5.4: participants approached the
  // robot to ask); under way it follows the robot until within range, or gives up.
  void update_approach(double t, const RobotAppearance& robot) {
    const Eigen::Vector2d r = robot.pose.position();
    const double dist = (r - pose.position()).norm();
    const double reach_m = std::max(0.0, options.attention_range_m - 0.5);
    if (mode == Mode::kApproachRobot) {
      if (!robot_in_view) {
        end_approach(t, "lost-sight");
      } else if (dist <= reach_m) {
        end_approach(t, "in-range");
      } else if (approach_walked_m > traits.detour_m + 0.5) {
        end_approach(t, "too-far");
      } else {
        const geometry::TravelTimeField field(speeds, {{pose.position()}, {}});
        const auto c = nav_grid.cell_in_grid(r);
        if (!c || !std::isfinite(field.time_at(*c))) {
          end_approach(t, "unreachable");
        } else {
          start_path(field, r);
        }
      }
      return;
    }
    if (!may_ask || !traits.asks || traits.detour_m <= 0.0 || !robot_in_view) return;
    if (mode != Mode::kWalkToDesk && mode != Mode::kExploring && mode != Mode::kIdle) return;
    if (dist <= options.attention_range_m || dist - reach_m > traits.detour_m) return;
    if (t - std::max(last_question_s, last_dialogue_end_s) < options.ask_cooldown_s) return;
    if (t - last_approach_s < options.ask_cooldown_s) return;
    const char* reason = would_ask();
    if (reason == nullptr) return;
    const geometry::TravelTimeField field(speeds, {{pose.position()}, {}});
    const auto c = nav_grid.cell_in_grid(r);
    if (!c || !std::isfinite(field.time_at(*c))) return;
    mode = Mode::kApproachRobot;
    goal_desk = -1;
    approach_walked_m = 0.0;
    start_path(field, r);
    emit(t, "person-approach-robot",
         Json{{"distance_m", round_mm(dist)},
              {"detour_m", round_mm(traits.detour_m)},
              {"reason", reason}});
  }

  void end_approach(double t, const char* outcome) {
    emit(t, "person-approach-end",
         Json{{"outcome", outcome}, {"walked_m", round_mm(approach_walked_m)}});
    mode = Mode::kIdle;
    path.clear();
    need_choice = true;
    last_approach_s = t;
  }

  // ---- answers ----
  [[nodiscard]] double noisy_bearing(const Eigen::Vector2d& to) {
    const double noise =
        geometry::deg_to_rad(options.pointing_noise_deg) * coseek::standard_normal(rng);
    if ((to - pose.position()).norm() < 1e-6) return geometry::wrap_angle(pose.yaw + noise);
    return geometry::wrap_angle(geometry::bearing(pose.position(), to) + noise);
  }

  // Searches (finished, or under way now) overlapping [from, to].
  [[nodiscard]] std::vector<SearchRecord> searches_in(double from_s, double to_s,
                                                      double now_s) const {
    std::vector<SearchRecord> out;
    for (const SearchRecord& r : records) {
      if (r.end_s >= from_s && r.start_s <= to_s) out.push_back(r);
    }
    if (mode == Mode::kSearching && search_start_s <= to_s && now_s >= from_s) {
      out.push_back({goal_desk, search_start_s, now_s});
    }
    return out;
  }

  // A desk other than `not_index` for a wrong pointing: a random known one, else any.
  [[nodiscard]] int wrong_desk(int not_index) {
    std::vector<int> pool;
    for (std::size_t k = 0; k < desks.size(); ++k) {
      if (static_cast<int>(k) != not_index && desks[k].known) pool.push_back(static_cast<int>(k));
    }
    if (pool.empty()) {
      for (std::size_t k = 0; k < desks.size(); ++k) {
        if (static_cast<int>(k) != not_index) pool.push_back(static_cast<int>(k));
      }
    }
    if (pool.empty()) return -1;
    const std::size_t i =
        std::min(pool.size() - 1, static_cast<std::size_t>(coseek::uniform01(rng) * pool.size()));
    return pool[i];
  }

  // The nearest desk to p whose top edge is within indicated_desk_radius_m.
  [[nodiscard]] int desk_near(const Eigen::Vector2d& p) const {
    int best = -1;
    double best_d = options.indicated_desk_radius_m;
    for (std::size_t k = 0; k < scene.desks.size(); ++k) {
      const double d = edge_distance(scene.desks[k], p);
      if (d <= best_d) {
        best_d = d;
        best = static_cast<int>(k);
      }
    }
    return best;
  }
};

SimulatedPerson::SimulatedPerson(const Scene& scene, std::vector<Target> targets,
                                 const PersonOptions& options, std::uint64_t seed, EventLog* log)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.scene = scene;
  m.targets = std::move(targets);
  m.options = options;
  m.rng.seed(seed);
  m.attention_rng.seed(coseek::derive_seed(seed, "attention"));
  m.memory_rng.seed(coseek::derive_seed(seed, "memory"));
  m.log = log;
  // Traits of this trial, from their own stream (three draws, always in this order).
  coseek::Rng traits_rng(coseek::derive_seed(seed, "traits"));
  const double u_asks = coseek::uniform01(traits_rng);
  const double u_back = coseek::uniform01(traits_rng);
  const double u_detour = coseek::uniform01(traits_rng);
  m.traits.asks = u_asks >= options.never_ask_probability;
  m.traits.ask_back_probability = std::clamp(
      options.ask_back_probability + options.ask_back_spread * (2.0 * u_back - 1.0), 0.0, 1.0);
  m.traits.detour_m = options.detour_max_m * u_detour;
  m.traits_to_log = options.never_ask_probability > 0.0 || options.ask_back_spread > 0.0 ||
                    options.detour_max_m > 0.0;
  m.pose = scene.person_start;
  m.target_found.assign(m.targets.size(), false);
  m.build(scene);
}

SimulatedPerson::~SimulatedPerson() = default;
SimulatedPerson::SimulatedPerson(SimulatedPerson&&) noexcept = default;
SimulatedPerson& SimulatedPerson::operator=(SimulatedPerson&&) noexcept = default;

PersonStepResult SimulatedPerson::step(double time_s, double dt_s, const RobotAppearance& robot) {
  Impl& m = *impl_;
  PersonStepResult out;
  if (m.traits_to_log) {
    m.emit(time_s, "person-traits",
           Json{{"asks", m.traits.asks},
                {"ask_back_probability", round_mm(m.traits.ask_back_probability)},
                {"detour_m", round_mm(m.traits.detour_m)}});
    m.traits_to_log = false;
  }
  if (time_s >= m.next_history_s) {
    m.history.emplace_back(time_s, m.pose.position());
    m.next_history_s = time_s + 1.0;
  }
  bool sighted = false;
  if (time_s + 1e-9 >= m.next_sight_s) {
    m.perceive(time_s, robot);
    m.forget_expired(time_s);
    m.next_sight_s = time_s + 1.0 / std::max(m.options.sight_rate_hz, 1e-3);
    sighted = true;
  }
  if (m.mode == Mode::kDone || m.all_found()) {
    m.mode = Mode::kDone;
    return out;
  }
  if (m.talking) return out;  // stands still while talking (a search pauses)
  if (sighted) m.update_approach(time_s, robot);

  if (m.mode == Mode::kExploring) {
    const Cell sc = m.sight_grid.cell_of(m.goal);
    const bool goal_seen = !m.sight_grid.contains(sc) || m.seen[m.sight_grid.index(sc)];
    if (goal_seen && time_s - m.last_choice_s >= m.options.explore_replan_s) m.need_choice = true;
  }
  if (m.mode == Mode::kIdle && time_s - m.last_choice_s >= 1.0) m.need_choice = true;
  if (m.need_choice && m.mode != Mode::kSearching && m.mode != Mode::kApproachRobot) {
    m.choose(time_s);
  }

  switch (m.mode) {
    case Mode::kWalkToDesk:
      m.walk(time_s, dt_s);
      if (m.arrived()) {
        const Desk& desk = m.scene.desks[m.goal_desk];
        m.pose.yaw = geometry::bearing(m.pose.position(), desk.center);
        m.mode = Mode::kSearching;
        m.search_left_s = m.options.search_time_s;
        m.search_start_s = time_s;
        m.emit(time_s, "person-search-start",
               Json{{"desk", desk.id}, {"position", point_json(m.pose.position())}});
      }
      break;
    case Mode::kSearching:
      m.search_left_s -= dt_s;
      if (m.search_left_s <= 1e-9) m.finish_search(time_s, out);
      break;
    case Mode::kExploring:
      m.walk(time_s, dt_s);
      if (m.arrived()) m.need_choice = true;
      break;
    case Mode::kApproachRobot: {
      const Eigen::Vector2d before = m.pose.position();
      m.walk(time_s, dt_s);
      m.approach_walked_m += (m.pose.position() - before).norm();
      if (m.arrived()) m.end_approach(time_s, "arrived");
      break;
    }
    case Mode::kIdle:
    case Mode::kDone:
      break;
  }
  return out;
}

void SimulatedPerson::set_talking(bool talking) { impl_->talking = talking; }
void SimulatedPerson::set_may_ask(bool may_ask) { impl_->may_ask = may_ask; }

void SimulatedPerson::dialogue_ended(double time_s) {
  Impl& m = *impl_;
  m.last_dialogue_end_s = time_s;
  // thesis 5.4: after asking, people chose a target closer to where they stood.
  if (m.options.rechoose_after_dialogue &&
      (m.mode == Mode::kWalkToDesk || m.mode == Mode::kExploring || m.mode == Mode::kIdle)) {
    m.need_choice = true;
  }
}

reasoning::Answer SimulatedPerson::answer(const RobotQuestion& question,
                                          const Eigen::Vector2d& robot_m, double time_s) {
  Impl& m = *impl_;
  const bool wrong = coseek::uniform01(m.rng) < m.options.answer_error_rate;
  Json fields{{"question", question_name(question.question)},
              {"about_from_s", round_cs(question.about_from_s)},
              {"about_to_s", round_cs(question.about_to_s)},
              {"robot", point_json(robot_m)}};
  const std::vector<SearchRecord> in =
      m.searches_in(question.about_from_s, question.about_to_s, time_s);
  reasoning::Answer result;
  if (const auto* here = std::get_if<reasoning::DidYouSearchHere>(&question.question)) {
    // Yes when a desk searched then has its centre near the point, or the point lies in the hull
    // of the tops of the desks searched then.
    bool truth = false;
    std::vector<Eigen::Vector2d> corners;
    for (const SearchRecord& r : in) {
      const Desk& d = m.scene.desks[r.desk_index];
      if ((d.center - here->point_m).norm() <= m.options.did_you_search_radius_m) truth = true;
      for (const auto& c : d.corners()) corners.push_back(c);
    }
    if (!truth && in.size() >= 2)
      truth = geometry::inside_convex(geometry::convex_hull(corners), here->point_m);
    const bool said = wrong ? !truth : truth;
    if (said) {
      result = reasoning::Yes{};
    } else {
      result = reasoning::No{};
    }
    fields["point"] = point_json(here->point_m);
    fields["truth"] = truth;
    fields["answer"] = said ? "yes" : "no";
  } else {
    // Pointing: toward the latest desk searched in the interval ("Where did you search?") or
    // toward the next desk / exploration goal ("Where will you search next?").
    int desk = -1;
    std::optional<Eigen::Vector2d> target;
    if (std::holds_alternative<reasoning::WhereDidYouSearch>(question.question)) {
      const auto latest = std::max_element(
          in.begin(), in.end(),
          [](const SearchRecord& a, const SearchRecord& b) { return a.end_s < b.end_s; });
      if (latest != in.end()) {
        desk = latest->desk_index;
      } else if (!m.history.empty()) {
        // No search then: toward where it was at the interval's end.
        auto it = std::min_element(m.history.begin(), m.history.end(), [&](auto& a, auto& b) {
          return std::abs(a.first - question.about_to_s) < std::abs(b.first - question.about_to_s);
        });
        if ((it->second - m.pose.position()).norm() > 0.5) target = it->second;
      }
    } else {
      if (m.goal_desk >= 0) {
        desk = m.goal_desk;
      } else if (m.mode == Mode::kExploring) {
        target = m.goal;
      }
    }
    if (wrong) {
      const int w = m.wrong_desk(desk);
      if (w >= 0) {
        desk = w;
        target.reset();
      }
    }
    if (desk >= 0) target = m.scene.desks[desk].center;
    const double yaw = target ? m.noisy_bearing(*target) : m.noisy_bearing(m.pose.position());
    result = reasoning::PointedDirection{yaw};
    fields["answer"] = "point";
    fields["desk"] = desk >= 0 ? Json(m.desk_id(desk)) : Json(nullptr);
    fields["yaw_deg"] = std::round(geometry::rad_to_deg(yaw) * 10.0) / 10.0;
  }
  fields["error"] = wrong;
  m.emit(time_s, "person-answer", fields);
  return result;
}

std::optional<reasoning::PersonQuestion> SimulatedPerson::want_to_ask(double time_s,
                                                                      const RobotAppearance& robot,
                                                                      bool just_answered) {
  Impl& m = *impl_;
  if (m.all_found()) return std::nullopt;
  if ((robot.pose.position() - m.pose.position()).norm() > m.options.attention_range_m) {
    return std::nullopt;
  }
  if (just_answered) {
    // thesis 5.4: after answering, people often asked back, needed or not.
    if (coseek::uniform01(m.rng) >= m.traits.ask_back_probability) return std::nullopt;
  } else {
    if (!m.traits.asks || !m.robot_in_view) return std::nullopt;
    // Time spent talking is no time searching: the cooldown counts from the last dialogue's end,
    // whoever asked.
    if (time_s - std::max(m.last_question_s, m.last_dialogue_end_s) < m.options.ask_cooldown_s) {
      return std::nullopt;
    }
  }
  std::optional<reasoning::PersonQuestion> q;
  const char* reason = "";
  m.asked_desk.reset();
  const bool next_uncertain = m.goal_desk >= 0 && m.mode == Mode::kWalkToDesk &&
                              m.desks[m.goal_desk].robot == RobotBelief::kUnknown &&
                              !m.desks[m.goal_desk].asked;
  if (m.robot_unseen_gap_s >= m.options.long_unseen_s && !m.asked_where_since_sighting) {
    q = reasoning::WhereHaveYouSearched{};
    reason = "robot-long-unseen";
    m.asked_where_since_sighting = true;
  } else if (next_uncertain) {
    const Desk& d = m.scene.desks[m.goal_desk];
    q = reasoning::HaveYouSearchedThere{m.noisy_bearing(d.center)};
    m.desks[m.goal_desk].asked = true;
    m.asked_desk = m.goal_desk;
    reason = "next-desk-uncertain";
  } else if (m.mode == Mode::kExploring || m.mode == Mode::kIdle) {
    q = reasoning::WhereWillYouSearch{};
    reason = "exploring";
  } else if (just_answered) {
    q = reasoning::WhereWillYouSearch{};
    reason = "ask-back";
  }
  if (!q) return std::nullopt;
  if (just_answered) reason = "ask-back";
  m.last_question_s = time_s;
  Json fields{{"question", question_name(*q)}, {"reason", reason}};
  if (const auto* h = std::get_if<reasoning::HaveYouSearchedThere>(&*q)) {
    fields["desk"] = m.desk_id(*m.asked_desk);
    fields["yaw_deg"] = std::round(geometry::rad_to_deg(h->pointing_yaw_rad) * 10.0) / 10.0;
  }
  m.emit(time_s, "person-question", fields);
  return q;
}

void SimulatedPerson::hear(const reasoning::PersonQuestion& question, const RobotReply& reply,
                           double time_s) {
  Impl& m = *impl_;
  using Kind = reasoning::RobotAnswer::Kind;
  std::vector<int> indicated;
  for (const Eigen::Vector2d& p : reply.indicated_points_m) {
    const int k = m.desk_near(p);
    if (k >= 0 && std::find(indicated.begin(), indicated.end(), k) == indicated.end()) {
      indicated.push_back(k);
    }
  }
  const Kind kind = reply.answer.kind;
  bool changed = false;
  if (std::holds_alternative<reasoning::HaveYouSearchedThere>(question)) {
    if (kind == Kind::kYes) {
      if (indicated.empty() && m.asked_desk) indicated.push_back(*m.asked_desk);
      for (int k : indicated) changed |= m.set_belief(k, RobotBelief::kSearched, "told", time_s);
    }
  } else if (kind == Kind::kPoint) {
    const bool past = std::holds_alternative<reasoning::WhereHaveYouSearched>(question);
    for (int k : indicated) {
      changed |=
          m.set_belief(k, past ? RobotBelief::kSearched : RobotBelief::kWillSearch, "told", time_s);
    }
  }
  Json ids = Json::array();
  for (int k : indicated) ids.push_back(m.desk_id(k));
  m.emit(time_s, "person-heard",
         Json{{"question", question_name(question)},
              {"reply", reasoning::to_string(kind)},
              {"desks", ids}});
  // New beliefs: choose again (an unchanged picture keeps the current goal).
  if (changed &&
      (m.mode == Mode::kWalkToDesk || m.mode == Mode::kExploring || m.mode == Mode::kIdle)) {
    m.need_choice = true;
  }
}

void SimulatedPerson::told_target_found(std::size_t target_index, double time_s) {
  Impl& m = *impl_;
  if (target_index >= m.targets.size() || m.target_found[target_index]) return;
  m.target_found[target_index] = true;
  // The find is announced with its desk: the robot has searched that one.
  for (std::size_t k = 0; k < m.scene.desks.size(); ++k) {
    if (m.scene.desks[k].id == m.targets[target_index].desk_id) {
      m.set_belief(static_cast<int>(k), RobotBelief::kSearched, "told", time_s);
    }
  }
  if (m.all_found()) m.mode = Mode::kDone;
}

geometry::Pose2 SimulatedPerson::pose() const { return impl_->pose; }
double SimulatedPerson::distance_m() const { return impl_->distance_m; }
const std::vector<int>& SimulatedPerson::searched_desks() const { return impl_->searched_ids; }

std::optional<int> SimulatedPerson::next_desk() const {
  const Impl& m = *impl_;
  if ((m.mode == Mode::kWalkToDesk || m.mode == Mode::kSearching) && m.goal_desk >= 0) {
    return m.desk_id(m.goal_desk);
  }
  return std::nullopt;
}

std::string SimulatedPerson::activity() const {
  const Impl& m = *impl_;
  if (m.talking) return "talking";
  switch (m.mode) {
    case Mode::kWalkToDesk:
      return "walking-to-desk";
    case Mode::kSearching:
      return "searching";
    case Mode::kExploring:
      return "exploring";
    case Mode::kApproachRobot:
      return "approaching-robot";
    default:
      return "idle";
  }
}

const PersonOptions& SimulatedPerson::options() const { return impl_->options; }
const PersonTraits& SimulatedPerson::traits() const { return impl_->traits; }

}  // namespace coseek::sim
