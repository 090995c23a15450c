// Tours for recording: viewpoint selection, nearest-next ordering by grid path length, string-
// pulled grid paths, and time sampling of base and head motion. Waypoint files.

// GCC 12 reports a false dangling-pointer warning inside yaml-cpp 0.7's node iterators.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdangling-pointer"
#include <yaml-cpp/yaml.h>
#pragma GCC diagnostic pop

#include "coseek/sim/tour.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <queue>
#include <sstream>
#include <tuple>

#include "coseek/core/error.hpp"
#include "coseek/sim/primitives.hpp"

namespace coseek::sim {
namespace {

using geometry::Cell;
using geometry::kPi;
using geometry::Pose2;
using geometry::wrap_angle;

double lerp_angle(double a, double b, double alpha) { return a + alpha * wrap_angle(b - a); }

// ---------------------------------------------------------------------------------------------
// Base motion with head targets, then a head rate limit.

struct HeadTarget {
  double pan_rad = 0.0;
  double tilt_rad = 0.0;
  int desk_id = 0;
};

// Head target for a base pose and the path distance left to the current goal.
using HeadFn = std::function<HeadTarget(const Pose2& base, double remaining_m)>;

class MotionBuilder {
 public:
  MotionBuilder(const Pose2& start, const MotionOptions& motion) : motion_(motion), pose_(start) {}

  void start(const HeadFn& head, double remaining_m) { push(0.0, pose_, head(pose_, remaining_m)); }

  void turn_to(double yaw, double remaining_m, const HeadFn& head) {
    const double delta = wrap_angle(yaw - pose_.yaw);
    if (std::abs(delta) < 1e-9) return;
    const double duration = std::abs(delta) / motion_.turn_rate_rad_s;
    const int n = std::max(1, static_cast<int>(std::ceil(duration / motion_.sample_dt_s - 1e-9)));
    const Pose2 from = pose_;
    for (int k = 1; k <= n; ++k) {
      const double a = static_cast<double>(k) / n;
      Pose2 p = from;
      p.yaw = wrap_angle(from.yaw + a * delta);
      push(time_ + duration / n, p, head(p, remaining_m));
    }
    pose_.yaw = wrap_angle(yaw);
  }

  // Straight drive to `to`; remaining path distance falls from remaining_start_m by the leg.
  void drive_to(const Eigen::Vector2d& to, double remaining_start_m, const HeadFn& head) {
    const Eigen::Vector2d from = pose_.position();
    const double length = (to - from).norm();
    if (length < 1e-9) return;
    const double duration = length / motion_.speed_mps;
    const int n = std::max(1, static_cast<int>(std::ceil(duration / motion_.sample_dt_s - 1e-9)));
    for (int k = 1; k <= n; ++k) {
      const double a = static_cast<double>(k) / n;
      Pose2 p = pose_;
      const Eigen::Vector2d q = from + a * (to - from);
      p.x = q.x();
      p.y = q.y();
      push(time_ + duration / n, p, head(p, remaining_start_m - a * length));
    }
    pose_.x = to.x();
    pose_.y = to.y();
  }

  void wait(double duration, const HeadFn& head) {
    if (duration <= 0) return;
    const int n = std::max(1, static_cast<int>(std::ceil(duration / motion_.sample_dt_s - 1e-9)));
    for (int k = 1; k <= n; ++k) push(time_ + duration / n, pose_, head(pose_, 0.0));
  }

  [[nodiscard]] const Pose2& pose() const { return pose_; }

  // Applies the head rate limit (starting at the first target) and returns the trajectory.
  [[nodiscard]] Trajectory finish(const HeadOptions& head) const {
    Trajectory out;
    out.samples.reserve(samples_.size());
    double pan = 0, tilt = 0;
    for (std::size_t i = 0; i < samples_.size(); ++i) {
      const Raw& r = samples_[i];
      const double pan_target = std::clamp(r.target.pan_rad, -head.max_pan_rad, head.max_pan_rad);
      const double tilt_target =
          std::clamp(r.target.tilt_rad, head.min_tilt_rad, head.max_tilt_rad);
      if (i == 0) {
        pan = pan_target;
        tilt = tilt_target;
      } else {
        const double step = motion_.head_rate_rad_s * (r.time_s - samples_[i - 1].time_s);
        pan += std::clamp(pan_target - pan, -step, step);
        tilt += std::clamp(tilt_target - tilt, -step, step);
      }
      TrajectorySample s;
      s.time_s = r.time_s;
      s.base = r.base;
      s.pan_rad = pan;
      s.tilt_rad = tilt;
      s.desk_id = r.target.desk_id;
      out.samples.push_back(s);
    }
    return out;
  }

 private:
  struct Raw {
    double time_s;
    Pose2 base;
    HeadTarget target;
  };
  void push(double t, const Pose2& p, const HeadTarget& h) {
    time_ = t;
    samples_.push_back({t, p, h});
  }

  MotionOptions motion_;
  Pose2 pose_;
  double time_ = 0.0;
  std::vector<Raw> samples_;
};

// ---------------------------------------------------------------------------------------------
// Line of sight against box primitives (slab test in the box frame).

bool segment_hits_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const BoxPrimitive& box) {
  const double c = std::cos(box.yaw_rad), s = std::sin(box.yaw_rad);
  auto to_local = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d d = p - box.center;
    return Eigen::Vector3d(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  };
  const Eigen::Vector3d la = to_local(a), lb = to_local(b);
  const Eigen::Vector3d dir = lb - la;
  double t0 = 0.0, t1 = 1.0;
  for (int k = 0; k < 3; ++k) {
    const double h = box.half_extents[k];
    if (std::abs(dir[k]) < 1e-12) {
      if (std::abs(la[k]) > h) return false;
      continue;
    }
    double ta = (-h - la[k]) / dir[k], tb = (h - la[k]) / dir[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// Edge distance from p to the desk top's rectangle (0 inside).
double distance_to_desk(const Desk& d, const Eigen::Vector2d& p) {
  const double c = std::cos(d.yaw_rad), s = std::sin(d.yaw_rad);
  const Eigen::Vector2d q = p - d.center;
  const double ox = std::max(std::abs(c * q.x() + s * q.y()) - 0.5 * d.size_m.x(), 0.0);
  const double oy = std::max(std::abs(-s * q.x() + c * q.y()) - 0.5 * d.size_m.y(), 0.0);
  return std::hypot(ox, oy);
}

constexpr double kSqrt2 = 1.4142135623730951;
const int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
const int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

// Neighbour k of c is enterable: free, and a diagonal does not cut a blocked corner.
bool can_step(const geometry::Grid2& g, const std::vector<std::uint8_t>& blocked, const Cell& c,
              int k) {
  const Cell n{c.x + kDx[k], c.y + kDy[k]};
  if (!g.contains(n) || blocked[g.index(n)]) return false;
  if (k >= 4) {
    const Cell a{c.x + kDx[k], c.y}, b{c.x, c.y + kDy[k]};
    if (blocked[g.index(a)] || blocked[g.index(b)]) return false;
  }
  return true;
}

// Dijkstra over free cells from `source`; distances in metres, parents as cell indices.
void dijkstra(const NavigationGrid& nav, const Cell& source, std::vector<double>& dist,
              std::vector<std::int64_t>& parent) {
  const geometry::Grid2& g = nav.grid;
  dist.assign(g.size(), std::numeric_limits<double>::infinity());
  parent.assign(g.size(), -1);
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  dist[g.index(source)] = 0.0;
  open.push({0.0, g.index(source)});
  while (!open.empty()) {
    const auto [d, i] = open.top();
    open.pop();
    if (d > dist[i]) continue;
    const Cell c = g.cell_at(i);
    for (int k = 0; k < 8; ++k) {
      if (!can_step(g, nav.blocked, c, k)) continue;
      const std::size_t j = g.index({c.x + kDx[k], c.y + kDy[k]});
      const double nd = d + (k < 4 ? 1.0 : kSqrt2) * g.resolution;
      if (nd < dist[j]) {
        dist[j] = nd;
        parent[j] = static_cast<std::int64_t>(i);
        open.push({nd, j});
      }
    }
  }
}

std::vector<Eigen::Vector2d> string_pull(const NavigationGrid& nav,
                                         const std::vector<Eigen::Vector2d>& pts) {
  if (pts.size() <= 2) return pts;
  std::vector<Eigen::Vector2d> out{pts.front()};
  std::size_t i = 0;
  while (i + 1 < pts.size()) {
    std::size_t j = i + 1;
    while (j + 1 < pts.size() && nav.segment_free(pts[i], pts[j + 1])) ++j;
    out.push_back(pts[j]);
    i = j;
  }
  return out;
}

std::vector<Eigen::Vector2d> extract_path(const NavigationGrid& nav,
                                          const std::vector<std::int64_t>& parent,
                                          const Eigen::Vector2d& from, std::size_t goal) {
  std::vector<Eigen::Vector2d> cells;
  for (std::int64_t i = static_cast<std::int64_t>(goal); i >= 0;
       i = parent[static_cast<std::size_t>(i)]) {
    cells.push_back(nav.grid.center_of(nav.grid.cell_at(static_cast<std::size_t>(i))));
  }
  std::reverse(cells.begin(), cells.end());
  // Start at the exact position (the first cell centre is within half a cell of it).
  cells.front() = from;
  return string_pull(nav, cells);
}

}  // namespace

// ---------------------------------------------------------------------------------------------

TrajectorySample Trajectory::at(double t) const {
  if (samples.empty()) return {};
  if (t <= samples.front().time_s) return samples.front();
  if (t >= samples.back().time_s) return samples.back();
  auto it = std::upper_bound(samples.begin(), samples.end(), t,
                             [](double v, const TrajectorySample& s) { return v < s.time_s; });
  const TrajectorySample& b = *it;
  const TrajectorySample& a = *std::prev(it);
  const double span = b.time_s - a.time_s;
  const double alpha = span > 0 ? (t - a.time_s) / span : 0.0;
  TrajectorySample out;
  out.time_s = t;
  out.base.x = a.base.x + alpha * (b.base.x - a.base.x);
  out.base.y = a.base.y + alpha * (b.base.y - a.base.y);
  out.base.yaw = wrap_angle(lerp_angle(a.base.yaw, b.base.yaw, alpha));
  out.pan_rad = a.pan_rad + alpha * (b.pan_rad - a.pan_rad);
  out.tilt_rad = a.tilt_rad + alpha * (b.tilt_rad - a.tilt_rad);
  out.desk_id = alpha < 0.5 ? a.desk_id : b.desk_id;
  return out;
}

double Trajectory::path_length_m() const {
  double length = 0;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    length += (samples[i].base.position() - samples[i - 1].base.position()).norm();
  }
  return length;
}

bool NavigationGrid::free_at(const Eigen::Vector2d& p) const {
  const auto c = grid.cell_in_grid(p);
  return c && !blocked[grid.index(*c)];
}

bool NavigationGrid::reachable_at(const Eigen::Vector2d& p) const {
  const auto c = grid.cell_in_grid(p);
  return c && reachable[grid.index(*c)];
}

bool NavigationGrid::segment_free(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  const double length = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(length / (grid.resolution / 8.0))));
  for (int k = 0; k <= n; ++k) {
    if (!free_at(a + (b - a) * (static_cast<double>(k) / n))) return false;
  }
  return true;
}

NavigationGrid build_navigation_grid(const Scene& scene, const NavigationOptions& options) {
  NavigationGrid nav;
  const ScenePrimitives prims = build_primitives(scene, {});
  const Eigen::Vector2d pad = Eigen::Vector2d::Constant(1.0);
  nav.grid = geometry::Grid2::covering(scene.min_corner() - pad, scene.max_corner() + pad,
                                       options.resolution_m);
  nav.blocked = rasterize_obstacles(prims, nav.grid, options.z_min_m, options.z_max_m,
                                    options.robot_radius_m);
  nav.reachable.assign(nav.grid.size(), 0);
  const auto start = nav.grid.cell_in_grid(scene.robot_start.position());
  if (!start || nav.blocked[nav.grid.index(*start)]) return nav;
  std::vector<std::size_t> stack{nav.grid.index(*start)};
  nav.reachable[stack.back()] = 1;
  while (!stack.empty()) {
    const Cell c = nav.grid.cell_at(stack.back());
    stack.pop_back();
    for (int k = 0; k < 8; ++k) {
      if (!can_step(nav.grid, nav.blocked, c, k)) continue;
      const std::size_t j = nav.grid.index({c.x + kDx[k], c.y + kDy[k]});
      if (nav.reachable[j]) continue;
      nav.reachable[j] = 1;
      stack.push_back(j);
    }
  }
  return nav;
}

std::vector<Eigen::Vector2d> plan_path(const NavigationGrid& nav, const Eigen::Vector2d& a,
                                       const Eigen::Vector2d& b) {
  const auto ca = nav.grid.cell_in_grid(a), cb = nav.grid.cell_in_grid(b);
  if (!ca || !cb || nav.blocked[nav.grid.index(*ca)] || nav.blocked[nav.grid.index(*cb)]) return {};
  std::vector<double> dist;
  std::vector<std::int64_t> parent;
  dijkstra(nav, *ca, dist, parent);
  if (!std::isfinite(dist[nav.grid.index(*cb)])) return {};
  std::vector<Eigen::Vector2d> path = extract_path(nav, parent, a, nav.grid.index(*cb));
  if (path.size() == 1) path.push_back(b);
  if ((path.back() - b).norm() > 0) {
    if (nav.segment_free(path[path.size() - 2], b)) {
      path.back() = b;
    } else {
      path.push_back(b);
    }
  }
  return path;
}

// ---------------------------------------------------------------------------------------------
// Tour stages: a viewpoint per desk, the visiting order with paths, then time sampling.

namespace {

// Points on the desk's top the camera must see: the centre (raised by desk_look_height_m) first,
// then the four corners inset by 15 %.
std::vector<Eigen::Vector3d> desk_view_marks(const Desk& desk, const TourOptions& options) {
  const Eigen::Vector3d centre(desk.center.x(), desk.center.y(),
                               desk.top_height_m + options.desk_look_height_m);
  std::vector<Eigen::Vector3d> marks{centre};
  for (const auto& corner : desk.corners()) {
    const Eigen::Vector2d p = desk.center + 0.85 * (corner - desk.center);
    marks.emplace_back(p.x(), p.y(), desk.top_height_m + 0.005);
  }
  return marks;
}

// A reachable cell at a viewing distance from a desk, scored by how far that distance is from
// the preferred one.
struct ViewCandidate {
  double score;
  std::size_t index;  // cell index in the navigation grid
  double edge_m;      // distance to the top's edge
};

// Reachable cells within [min_view_distance_m, max_view_distance_m] of the desk top's edge,
// best score first (ties by cell index).
std::vector<ViewCandidate> view_candidates(const Desk& desk, const NavigationGrid& nav,
                                           const TourOptions& options) {
  const geometry::Grid2& g = nav.grid;
  std::vector<ViewCandidate> cands;
  const double reach = options.max_view_distance_m + std::max(desk.size_m.x(), desk.size_m.y());
  const Cell lo = g.cell_of(desk.center - Eigen::Vector2d::Constant(reach));
  const Cell hi = g.cell_of(desk.center + Eigen::Vector2d::Constant(reach));
  for (int y = std::max(0, lo.y); y <= std::min(g.height - 1, hi.y); ++y) {
    for (int x = std::max(0, lo.x); x <= std::min(g.width - 1, hi.x); ++x) {
      const std::size_t i = g.index({x, y});
      if (!nav.reachable[i]) continue;
      const double edge = distance_to_desk(desk, g.center_of({x, y}));
      if (edge < options.min_view_distance_m || edge > options.max_view_distance_m) continue;
      cands.push_back({std::abs(edge - options.preferred_view_distance_m), i, edge});
    }
  }
  std::sort(cands.begin(), cands.end(), [](const ViewCandidate& a, const ViewCandidate& b) {
    return std::tie(a.score, a.index) < std::tie(b.score, b.index);
  });
  return cands;
}

// How many of `marks` the eye sees past every obstacle but the desk's own top and legs;
// centre_seen tells whether marks[0] is among them. Each sight line stops just short of its
// mark so that the desk top itself does not count.
int count_marks_seen(const Eigen::Vector3d& eye, const std::vector<Eigen::Vector3d>& marks,
                     const ScenePrimitives& prims, int desk_id, bool& centre_seen) {
  int seen = 0;
  centre_seen = false;
  for (std::size_t m = 0; m < marks.size(); ++m) {
    const Eigen::Vector3d end = eye + 0.995 * (marks[m] - eye);
    bool clear = true;
    for (const BoxPrimitive& b : prims.boxes) {
      const ElementKind kind = label_kind(b.label);
      if (kind == ElementKind::kFloor) continue;
      if ((kind == ElementKind::kDeskTop || kind == ElementKind::kDeskLeg) &&
          label_index(b.label) == desk_id) {
        continue;
      }
      if (segment_hits_box(eye, end, b)) {
        clear = false;
        break;
      }
    }
    if (clear) {
      ++seen;
      if (m == 0) centre_seen = true;
    }
  }
  return seen;
}

// Base pose on the centre of cell `index`, facing the desk's centre.
Pose2 facing_desk(const geometry::Grid2& g, std::size_t index, const Desk& desk) {
  const Eigen::Vector2d p = g.center_of(g.cell_at(index));
  return Pose2{p.x(), p.y(), std::atan2(desk.center.y() - p.y(), desk.center.x() - p.x())};
}

// The desk's viewpoint: the first candidate (closest to the preferred distance) that sees all
// marks; else the one that sees most, as long as it sees the centre. Empty when none sees the
// centre.
std::optional<Viewpoint> choose_viewpoint(const Desk& desk, const NavigationGrid& nav,
                                          const ScenePrimitives& prims,
                                          const TourOptions& options) {
  const geometry::Grid2& g = nav.grid;
  const std::vector<Eigen::Vector3d> marks = desk_view_marks(desk, options);
  int best_seen = 0;
  std::optional<ViewCandidate> best;
  for (const ViewCandidate& c : view_candidates(desk, nav, options)) {
    const Pose2 base = facing_desk(g, c.index, desk);
    const Eigen::Vector2d mount = base.transform({options.head.forward_offset_m, 0.0});
    const Eigen::Vector3d eye(mount.x(), mount.y(), options.head.mount_height_m);
    bool centre_seen = false;
    const int seen = count_marks_seen(eye, marks, prims, desk.id, centre_seen);
    if (!centre_seen) continue;
    if (seen > best_seen) {
      best_seen = seen;
      best = c;
    }
    if (seen == static_cast<int>(marks.size())) break;
  }
  if (!best) return std::nullopt;
  Viewpoint v;
  v.desk_id = desk.id;
  v.base = facing_desk(g, best->index, desk);
  v.distance_to_edge_m = best->edge_m;
  aim_head(v.base, marks.front(), options.head, v.pan_rad, v.tilt_rad);
  return v;
}

// Orders the viewpoints nearest next by grid path length from `start` and appends them, with
// the string-pulled path to each, to plan.viewpoints and plan.paths.
void visit_nearest_next(const NavigationGrid& nav, const Eigen::Vector2d& start,
                        const std::vector<Viewpoint>& candidates, TourPlan& plan) {
  const geometry::Grid2& g = nav.grid;
  Eigen::Vector2d here = start;
  std::vector<char> visited(candidates.size(), 0);
  std::vector<double> dist;
  std::vector<std::int64_t> parent;
  for (std::size_t step = 0; step < candidates.size(); ++step) {
    dijkstra(nav, g.cell_of(here), dist, parent);
    std::optional<std::size_t> next;
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      if (visited[k]) continue;
      const double d = dist[g.index(g.cell_of(candidates[k].base.position()))];
      if (!std::isfinite(d)) continue;
      if (!next || d < dist[g.index(g.cell_of(candidates[*next].base.position()))]) next = k;
    }
    if (!next) break;  // cannot happen: candidates are reachable from the start
    visited[*next] = 1;
    const Viewpoint& v = candidates[*next];
    std::vector<Eigen::Vector2d> path =
        extract_path(nav, parent, here, g.index(g.cell_of(v.base.position())));
    if (path.size() == 1) path.push_back(v.base.position());
    path.back() = v.base.position();
    plan.viewpoints.push_back(v);
    plan.paths.push_back(std::move(path));
    here = v.base.position();
  }
}

// Time sampling of the plan: along each path turn and drive, looking ahead until within
// look_ahead_m of the viewpoint, then at the desk; at the viewpoint face the desk and dwell.
Trajectory sample_tour(const Scene& scene, const TourPlan& plan, const TourOptions& options) {
  const MotionOptions& motion = options.motion;
  MotionBuilder builder(scene.robot_start, motion);
  auto looking_ahead = [&](const Pose2&, double) {
    return HeadTarget{0.0, motion.drive_tilt_rad, 0};
  };
  if (plan.viewpoints.empty()) {
    builder.start(looking_ahead, 0.0);
  }
  for (std::size_t i = 0; i < plan.viewpoints.size(); ++i) {
    const Viewpoint& v = plan.viewpoints[i];
    const Desk& desk = *scene.find_desk(v.desk_id);
    const Eigen::Vector3d centre(desk.center.x(), desk.center.y(),
                                 desk.top_height_m + options.desk_look_height_m);
    const HeadFn head = [&, centre](const Pose2& base, double remaining_m) {
      if (remaining_m > options.look_ahead_m) return HeadTarget{0.0, motion.drive_tilt_rad, 0};
      HeadTarget h;
      aim_head(base, centre, options.head, h.pan_rad, h.tilt_rad);
      h.desk_id = v.desk_id;
      return h;
    };
    const auto& path = plan.paths[i];
    double remaining = 0;
    for (std::size_t k = 1; k < path.size(); ++k) remaining += (path[k] - path[k - 1]).norm();
    if (i == 0) builder.start(head, remaining);
    for (std::size_t k = 1; k < path.size(); ++k) {
      const Eigen::Vector2d d = path[k] - builder.pose().position();
      if (d.norm() < 1e-9) continue;
      builder.turn_to(std::atan2(d.y(), d.x()), remaining, head);
      builder.drive_to(path[k], remaining, head);
      remaining -= d.norm();
    }
    builder.turn_to(v.base.yaw, 0.0, head);
    builder.wait(options.dwell_s, head);
  }
  return builder.finish(options.head);
}

}  // namespace

TourPlan plan_tour(const Scene& scene, const TourOptions& options) {
  const NavigationGrid nav = build_navigation_grid(scene, options.navigation);
  if (!nav.free_at(scene.robot_start.position())) {
    throw Error("scene " + scene.name + ": robot_start (" + std::to_string(scene.robot_start.x) +
                ", " + std::to_string(scene.robot_start.y) +
                ") is inside an obstacle inflated by the robot radius");
  }
  const ScenePrimitives prims = build_primitives(scene, {});
  TourPlan plan;
  std::vector<Viewpoint> candidates;  // one per viewable desk, in scene order
  for (const Desk& desk : scene.desks) {
    std::optional<Viewpoint> v = choose_viewpoint(desk, nav, prims, options);
    if (!v) {
      plan.unviewable_desks.push_back(desk.id);
      continue;
    }
    candidates.push_back(*v);
  }
  visit_nearest_next(nav, scene.robot_start.position(), candidates, plan);
  plan.trajectory = sample_tour(scene, plan, options);
  return plan;
}

// ---------------------------------------------------------------------------------------------
// Waypoint files

std::vector<Waypoint> parse_waypoints(const std::string& text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw Error::at(file, e.mark.line + 1, e.mark.column + 1, e.msg);
  }
  auto fail = [&](const YAML::Node& node, const std::string& msg) {
    const YAML::Mark m = node.Mark();
    if (m.line < 0) throw Error::in_file(file, msg);
    throw Error::at(file, m.line + 1, m.column + 1, msg);
  };
  if (!root.IsSequence()) {
    if (!root.IsDefined() || root.IsNull()) throw Error::in_file(file, "no waypoints");
    fail(root, "expected a list of waypoints {x, y, yaw_deg?, pan_deg?, tilt_deg?, wait_s?}");
  }
  if (root.size() == 0) throw Error::in_file(file, "no waypoints");
  std::vector<Waypoint> out;
  for (std::size_t i = 0; i < root.size(); ++i) {
    const YAML::Node item = root[i];
    if (!item.IsMap()) fail(item, "waypoint " + std::to_string(i + 1) + ": expected a mapping");
    Waypoint w;
    w.line = item.Mark().line + 1;
    w.column = item.Mark().column + 1;
    bool has_x = false, has_y = false;
    for (const auto& kv : item) {
      const std::string key = kv.first.as<std::string>();
      auto num = [&]() {
        double v = 0;
        try {
          if (!kv.second.IsScalar()) throw YAML::Exception(kv.second.Mark(), "");
          v = kv.second.as<double>();
        } catch (const YAML::Exception&) {
          fail(kv.second, key + ": expected a number");
        }
        if (!std::isfinite(v)) fail(kv.second, key + ": expected a finite number");
        return v;
      };
      if (key == "x") {
        w.position.x() = num();
        has_x = true;
      } else if (key == "y") {
        w.position.y() = num();
        has_y = true;
      } else if (key == "yaw_deg") {
        w.yaw_rad = geometry::deg_to_rad(num());
      } else if (key == "pan_deg") {
        w.pan_rad = geometry::deg_to_rad(num());
      } else if (key == "tilt_deg") {
        w.tilt_rad = geometry::deg_to_rad(num());
      } else if (key == "wait_s") {
        w.wait_s = num();
        if (w.wait_s < 0) fail(kv.second, "wait_s must be >= 0");
      } else {
        fail(kv.first,
             "unknown key '" + key + "' (expected x, y, yaw_deg, pan_deg, tilt_deg, wait_s)");
      }
    }
    if (!has_x || !has_y) {
      fail(item, "waypoint " + std::to_string(i + 1) + ": missing " + (has_x ? "y" : "x"));
    }
    out.push_back(w);
  }
  return out;
}

std::vector<Waypoint> load_waypoints(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) {
    throw Error::in_file(path.string(),
                         std::filesystem::exists(path) ? "cannot open" : "file not found");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_waypoints(ss.str(), path.string());
}

void check_waypoints(const Scene& scene, const std::vector<Waypoint>& waypoints,
                     const std::string& file, const NavigationOptions& options) {
  const NavigationGrid nav = build_navigation_grid(scene, options);
  auto where = [&](const Eigen::Vector2d& p) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "(%.2f, %.2f)", p.x(), p.y());
    return std::string(buf);
  };
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const Waypoint& w = waypoints[i];
    if (!nav.free_at(w.position)) {
      throw Error::at(file, w.line, w.column,
                      "waypoint " + std::to_string(i + 1) + " " + where(w.position) +
                          " is inside an obstacle of scene '" + scene.name +
                          "' (inflated by the robot radius " +
                          std::to_string(options.robot_radius_m).substr(0, 4) + " m)");
    }
    if (i == 0) continue;
    const Eigen::Vector2d a = waypoints[i - 1].position, b = w.position;
    const double length = (b - a).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(length / (options.resolution_m / 8))));
    for (int k = 0; k <= n; ++k) {
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / n);
      if (!nav.free_at(p)) {
        throw Error::at(file, w.line, w.column,
                        "the leg from waypoint " + std::to_string(i) + " to " +
                            std::to_string(i + 1) + " runs into an obstacle at " + where(p));
      }
    }
  }
}

Trajectory trajectory_from_waypoints(const std::vector<Waypoint>& waypoints,
                                     const MotionOptions& motion, const HeadOptions& head) {
  if (waypoints.empty()) return {};
  const Waypoint& first = waypoints.front();
  double yaw0 = first.yaw_rad.value_or(0.0);
  if (!first.yaw_rad && waypoints.size() > 1) {
    const Eigen::Vector2d d = waypoints[1].position - first.position;
    if (d.norm() > 1e-9) yaw0 = std::atan2(d.y(), d.x());
  }
  MotionBuilder builder(Pose2{first.position.x(), first.position.y(), yaw0}, motion);
  auto at_waypoint = [&](const Waypoint& w) -> HeadFn {
    const HeadTarget h{w.pan_rad.value_or(0.0), w.tilt_rad.value_or(motion.drive_tilt_rad), 0};
    return [h](const Pose2&, double) { return h; };
  };
  const HeadFn driving = [&](const Pose2&, double) {
    return HeadTarget{0.0, motion.drive_tilt_rad, 0};
  };
  builder.start(at_waypoint(first), 0.0);
  builder.wait(first.wait_s, at_waypoint(first));
  for (std::size_t i = 1; i < waypoints.size(); ++i) {
    const Waypoint& w = waypoints[i];
    const Eigen::Vector2d d = w.position - builder.pose().position();
    if (d.norm() > 1e-9) {
      builder.turn_to(std::atan2(d.y(), d.x()), d.norm(), driving);
      builder.drive_to(w.position, d.norm(), driving);
    }
    if (w.yaw_rad) builder.turn_to(*w.yaw_rad, 0.0, at_waypoint(w));
    builder.wait(w.wait_s, at_waypoint(w));
  }
  return builder.finish(head);
}

}  // namespace coseek::sim
