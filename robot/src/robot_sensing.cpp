// The robot's sensing side: laser scans into the occupancy grid, RGB-D frames into the voxel map,
// the desk tracker and the detectors, and the desk-top coverage that decides when a desk counts as
// searched (docs/robot_agent.md, "Searched desks").

#include <algorithm>
#include <cmath>

#include "coseek/core/stopwatch.hpp"
#include "coseek/geometry/pointing.hpp"
#include "coseek/mapping/cell_occupancy.hpp"
#include "robot_agent_impl.hpp"

namespace coseek::robot {
namespace {

using Clock = std::chrono::steady_clock;
using geometry::Cell;

// Sets to 1 the cells of box [c0, c1] whose centres pass inside_convex(poly, centre, 0): row by
// row, the cells well inside the row's span between the edges are set directly and only those
// within two cells of its ends (or whole rows near a horizontal edge) are tested, which gives
// the same cells as testing each one.
void fill_convex(const geometry::Grid2& g, const std::vector<Eigen::Vector2d>& poly, Cell c0,
                 Cell c1, std::vector<std::uint8_t>& cells) {
  const std::size_t n = poly.size();
  auto test = [&](int x, int y) {
    if (geometry::inside_convex(poly, g.center_of({x, y}), 0.0)) cells[g.index({x, y})] = 1;
  };
  for (int y = c0.y; y <= c1.y; ++y) {
    const double py = g.center_of({c0.x, y}).y();
    double x_lo = -std::numeric_limits<double>::infinity();
    double x_hi = std::numeric_limits<double>::infinity();
    bool exact_row = false, empty_row = false;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d& a = poly[i];
      const Eigen::Vector2d e = poly[(i + 1) % n] - a;
      if (!(e.norm() > 0.0)) continue;
      // Inside this edge: e.x (py - a.y) - e.y (px - a.x) >= 0. A (nearly) horizontal edge keeps
      // or drops the whole row; within a micrometre of it the row is tested cell by cell.
      if (std::abs(e.y()) <= 1e-9 * std::abs(e.x())) {
        const double side = e.x() * (py - a.y());
        if (side < -1e-6 * std::abs(e.x())) empty_row = true;
        if (std::abs(side) <= 1e-6 * std::abs(e.x())) exact_row = true;
        continue;
      }
      const double at = a.x() + e.x() * (py - a.y()) / e.y();
      if (e.y() > 0.0) {
        x_hi = std::min(x_hi, at);
      } else {
        x_lo = std::max(x_lo, at);
      }
    }
    if (empty_row) continue;
    // Cell x has its centre at origin_x + (x + 0.5) resolution.
    const double fx_lo = (x_lo - g.origin_x) / g.resolution - 0.5;
    const double fx_hi = (x_hi - g.origin_x) / g.resolution - 0.5;
    if (!exact_row && !(fx_hi - fx_lo > 6.0)) exact_row = fx_hi >= c0.x - 3 && fx_lo <= c1.x + 3;
    if (exact_row) {
      for (int x = c0.x; x <= c1.x; ++x) test(x, y);
      continue;
    }
    if (fx_hi < c0.x - 3 || fx_lo > c1.x + 3) continue;
    const int a = static_cast<int>(std::max<double>(std::ceil(fx_lo), c0.x - 3));
    const int b = static_cast<int>(std::min<double>(std::floor(fx_hi), c1.x + 3));
    const int sure_from = std::max(a + 2, c0.x), sure_to = std::min(b - 2, c1.x);
    for (int x = std::max(a - 2, c0.x); x < sure_from && x <= c1.x; ++x) test(x, y);
    if (sure_from <= sure_to)
      std::fill(cells.begin() + static_cast<std::ptrdiff_t>(g.index({sure_from, y})),
                cells.begin() + static_cast<std::ptrdiff_t>(g.index({sure_to, y})) + 1, 1);
    for (int x = std::max(sure_to + 1, sure_from); x <= std::min(b + 2, c1.x); ++x) test(x, y);
  }
}

// The cell box covering a world box, clipped to the grid; false when empty.
bool cell_box(const geometry::Grid2& g, Eigen::Vector2d lo, Eigen::Vector2d hi, Cell& c0,
              Cell& c1) {
  c0 = g.cell_of(lo);
  c1 = g.cell_of(hi);
  c0.x = std::max(c0.x, 0);
  c0.y = std::max(c0.y, 0);
  c1.x = std::min(c1.x, g.width - 1);
  c1.y = std::min(c1.y, g.height - 1);
  return c0.x <= c1.x && c0.y <= c1.y;
}

}  // namespace

bool RobotAgent::Impl::sync_grid() {
  const geometry::Grid2& g = pipeline.occupancy().grid();
  if (g == grid) return false;
  grid = g;
  // Voxels above the body pass over it: the band ends at its top (docs/robot_agent.md, "Body").
  const mapping::HeightSliceOptions band{options.obstacle_min_z_m,
                                         std::min(options.obstacle_max_z_m, options.body_height_m)};
  if (!obstacle_band) {
    obstacle_band =
        std::make_unique<mapping::HeightSlice>(g, pipeline.voxel_map().resolution_m(), band);
    obstacle_band->recompute(pipeline.voxel_map().tree());
  } else {
    obstacle_band->set_grid(g, pipeline.voxel_map().tree());
  }
  top_z.follow(g);
  plane_in_view.follow(g);
  const auto& states = pipeline.occupancy().states();
  nav_states.assign(g.size(), 0);
  for (std::size_t i = 0; i < g.size(); ++i) {
    const bool band_occupied = obstacle_band->occupied(g.cell_at(i));
    nav_states[i] =
        band_occupied ? static_cast<std::uint8_t>(mapping::CellState::kOccupied) : states[i];
  }
  geometry::SpeedOptions so;
  so.nominal_speed_mps = options.speed_mps;
  so.inflation_radius_m = options.radius_m;
  robot_speeds = geometry::SpeedMap(g, mapping::occupancy_of(nav_states), so);
  pending_person_changes.clear();
  rebuild_travel = true;
  labels_dirty = true;
  return true;
}

void RobotAgent::Impl::update_nav_state(std::size_t index,
                                        std::vector<geometry::SpeedMap::Change>& changes) {
  const Cell c = grid.cell_at(index);
  const std::uint8_t s = obstacle_band->occupied(c)
                             ? static_cast<std::uint8_t>(mapping::CellState::kOccupied)
                             : pipeline.occupancy().states()[index];
  if (s == nav_states[index]) return;
  nav_states[index] = s;
  changes.push_back({c, mapping::occupancy_of(static_cast<mapping::CellState>(s))});
}

void RobotAgent::Impl::sense_laser(double t, RobotSensors& sensors) {
  const auto t0 = Clock::now();
  const mapping::LaserScan scan = sensors.scan(pose, t);
  pipeline.integrate_scan(scan);
  ++counters.scans;
  if (!sync_grid()) {
    std::vector<geometry::SpeedMap::Change> changes;
    for (std::uint32_t i : pipeline.occupancy().changed_cells()) update_nav_state(i, changes);
    if (!changes.empty()) {
      robot_speeds.apply(changes);
      pending_person_changes.insert(pending_person_changes.end(), changes.begin(), changes.end());
    }
  }
  labels_dirty = true;
  timing.laser_s += seconds_since(t0);
}

void RobotAgent::Impl::sense_camera(double t, RobotSensors& sensors, RobotStepResult& result) {
  const perception::RgbdFrame& frame = sensors.rgbd(pose, pan_rad, tilt_rad, t);
  ++counters.frames;

  auto t0 = Clock::now();
  const std::vector<perception::Detection> detections = detector.detect(frame);
  timing.perception_s += seconds_since(t0);

  t0 = Clock::now();
  // A frame from the pose of the last integrated one adds nothing the voxel map has not seen.
  bool moved = true;
  if (last_integrated_camera) {
    const Eigen::Isometry3d d = last_integrated_camera->inverse() * frame.world_T_camera;
    moved = d.translation().norm() > 1e-3 || Eigen::AngleAxisd(d.rotation()).angle() > 1e-3;
  }
  if (moved) {
    // No PCL voxel grid: the voxel map keeps one endpoint per voxel itself (docs/mapping_voxel.md).
    // No PCL voxel grid: the voxel map keeps one endpoint per voxel itself (docs/map_command.md).
    pipeline.integrate_frame(frame, perception::FramePrefilter::kVoxelKey);
    last_integrated_camera = frame.world_T_camera;
    const bool grew = sync_grid();
    tracker.update(*pipeline.slice(), pipeline.voxel_map());
    if (!grew) {
      obstacle_band->update(pipeline.voxel_map().last_changes());
      std::vector<geometry::SpeedMap::Change> changes;
      for (const Cell& c : obstacle_band->last_changed_cells())
        update_nav_state(grid.index(c), changes);
      if (!changes.empty()) {
        robot_speeds.apply(changes);
        pending_person_changes.insert(pending_person_changes.end(), changes.begin(), changes.end());
      }
    }
    mark_top_and_view(frame);
    desks = tracker.desks();
    update_desk_status(t, result);
    labels_dirty = true;
  }
  timing.mapping_s += seconds_since(t0);

  t0 = Clock::now();
  const double reasoning_before_s = timing.reasoning_s;  // route estimation counts as reasoning
  // Apples: targets resting on a detected desk, each reported once (0.3 m apart, issue F).
  std::vector<perception::DeskSurface> surfaces;
  surfaces.reserve(desks.size());
  for (const perception::Desk& d : desks) surfaces.push_back({d.id, d.polygon, d.top_height_m});
  bool person_seen = false;
  for (const perception::Detection& det : detections) {
    if (!det.world_point) continue;
    if (det.kind == perception::DetectionKind::kTarget) {
      const auto desk = perception::assign_to_desk(*det.world_point, surfaces);
      if (!desk) continue;
      bool known = false;
      for (const auto& p : reported_targets) known = known || (p - *det.world_point).norm() < 0.3;
      if (known) continue;
      reported_targets.push_back(*det.world_point);
      result.target_detections.push_back(*det.world_point);
      const Eigen::Vector3d& p = *det.world_point;
      event(t, "target-detected", {{"position_m", {p.x(), p.y(), p.z()}}, {"desk", *desk}});
    } else if (det.kind == perception::DetectionKind::kPerson && !person_seen) {
      // Detections come in a deterministic order; the first person region is the person.
      person_seen = true;
      person_detected(t, det.world_point->head<2>());
    }
  }
  person_track.set_in_last_frame(person_seen);
  timing.perception_s += seconds_since(t0) - (timing.reasoning_s - reasoning_before_s);
}

void RobotAgent::Impl::mark_top_and_view(const perception::RgbdFrame& frame) {
  const geometry::Grid2& g = grid;
  const perception::CameraIntrinsics& k = frame.intrinsics;
  const Eigen::Isometry3d& T = frame.world_T_camera;
  const double band_min = pipeline.options().slice.min_z_m;
  const double band_max = pipeline.options().slice.max_z_m;
  // Desk tops seen from above: the highest depth point in the desk band per cell.
  const int stride = std::max(2, 2 * options.depth_stride);
  for (int v = 0; v < k.height; v += stride) {
    for (int u = 0; u < k.width; u += stride) {
      const float z = frame.depth_m[frame.pixel(u, v)];
      if (!(z > 0.0f) || !std::isfinite(z) || z > options.camera_max_range_m) continue;
      const Eigen::Vector3d p = T * k.back_project(u, v, z);
      if (p.z() < band_min || p.z() > band_max) continue;
      const auto c = g.cell_in_grid(p.head<2>());
      if (!c) continue;
      float& top = top_z.ref(*c);
      if (!(top >= static_cast<float>(p.z()))) top = static_cast<float>(p.z());
    }
  }
  // The desk-top plane inside the view: the image border's rays cut with the plane (clipped at
  // the camera's range), filled as a convex polygon. Occlusion is ignored: this only bounds where
  // a desk could extend unseen.
  const double h = planning.desk_height_m;
  const Eigen::Vector3d o = T.translation();
  std::vector<Eigen::Vector2d> pts;
  constexpr int kPerSide = 12;
  auto add_ray = [&](double u, double v) {
    const Eigen::Vector3d dc = k.back_project(u, v, 1.0);  // z = 1 along the optical axis
    const Eigen::Vector3d dw = T.linear() * dc;
    const double max_s = options.camera_max_range_m;  // in optical-axis depth units
    double s = max_s;
    if (dw.z() < -1e-9) s = std::min(max_s, (h - o.z()) / dw.z());
    pts.push_back((o + s * dw).head<2>());
  };
  for (int i = 0; i <= kPerSide; ++i) {
    const double a = static_cast<double>(i) / kPerSide;
    add_ray(a * (k.width - 1), 0.0);
    add_ray(a * (k.width - 1), k.height - 1.0);
    add_ray(0.0, a * (k.height - 1));
    add_ray(k.width - 1.0, a * (k.height - 1));
  }
  // Rays that cross the plane within range, and the range limit, bound the footprint; the cut
  // near the camera is where the bottom rays meet the plane.
  const std::vector<Eigen::Vector2d> hull = geometry::counter_clockwise(geometry::convex_hull(pts));
  if (hull.size() < 3) return;
  Eigen::Vector2d lo = hull.front(), hi = hull.front();
  for (const auto& p : hull) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Cell c0, c1;
  if (!cell_box(g, lo, hi, c0, c1)) return;
  fill_convex(g, hull, c0, c1, plane_in_view.values);
}

void RobotAgent::Impl::update_desk_status(double t, RobotStepResult& result) {
  const geometry::Grid2& g = grid;
  constexpr double kRingM = 0.15;
  const double tol = 0.25 * g.resolution;
  for (const perception::Desk& d : desks) {
    DeskRecord& rec = desk_records[d.id];
    if (rec.searched) continue;
    const std::vector<Eigen::Vector2d> poly = geometry::counter_clockwise(d.polygon);
    if (poly.size() < 3) continue;
    Eigen::Vector2d lo = poly.front(), hi = poly.front();
    for (const auto& p : poly) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    Cell c0, c1;
    if (!cell_box(g, lo.array() - kRingM - g.resolution, hi.array() + kRingM + g.resolution, c0,
                  c1))
      continue;
    std::size_t cells = 0, seen = 0, ring = 0, ring_seen = 0, person_cells = 0;
    const geometry::Grid2& lg = labels.grid();
    // Seen from above: a depth point at the top's height (within 6 cm below it).
    const float top_min = static_cast<float>(d.top_height_m - 0.06);
    for (int y = c0.y; y <= c1.y; ++y) {
      for (int x = c0.x; x <= c1.x; ++x) {
        const Eigen::Vector2d p = g.center_of({x, y});
        if (geometry::inside_convex(poly, p, tol)) {
          ++cells;
          if (top_z.at({x, y}) >= top_min) ++seen;
          if (lg.size() > 0) {
            const auto lc = lg.cell_in_grid(p);
            if (lc && (labels.coverage(*lc) & mapping::kSearchedByPerson)) ++person_cells;
          }
        } else if (geometry::distance_to_outline(poly, p) <= kRingM) {
          ++ring;
          if (plane_in_view.at({x, y})) ++ring_seen;
        }
      }
    }
    rec.cells = cells;
    rec.seen = seen;
    rec.ring_in_view = ring > 0 ? static_cast<double>(ring_seen) / ring : 0.0;
    const double area = geometry::polygon_area(poly);
    const double fraction = cells > 0 ? static_cast<double>(seen) / cells : 0.0;
    if (area < options.searched_min_area_m2 || fraction < options.searched_fraction ||
        rec.ring_in_view < options.searched_ring_fraction)
      continue;
    rec.searched = true;
    // A desk the robot believes the person searched (estimated, seen, told or the oracle) is not
    // searched again when the robot's camera happens to cover it: no search is reported. A desk
    // held as the person's counts whatever its cells show: an outline that grew in this frame is
    // marked again only at the next sighting.
    const bool held = person_desks.count(d.id) > 0;
    if (held || (2 * person_cells >= cells && cells > 0)) {
      event(t, "desk-covered",
            {{"desk", d.id},
             {"seen_fraction", fraction},
             {"held", held},
             {"reason",
              {{"rule", "known-searched-by-person"},
               {"detail", "the top was covered, but the person is believed to have searched it"},
               {"value", cells > 0 ? static_cast<double>(person_cells) / cells : 0.0},
               {"threshold", 0.5}}}});
      continue;
    }
    RobotSearchedDesk s;
    s.robot_desk_id = d.id;
    s.polygon = d.polygon;
    s.centre_m = geometry::polygon_centroid(poly);
    if (action && action->kind == reasoning::ActionKind::kObjectExploration &&
        (activity == RobotActivity::kGoingToDesk || activity == RobotActivity::kViewingDesk))
      s.target_desk_id = action->target_id;
    result.searched_desks.push_back(s);
    history.searched_desks.push_back(d.polygon);
    history.searched_desk_ids.push_back(d.id);
    event(t, "desk-searched",
          {{"desk", d.id},
           {"centre_m", {s.centre_m.x(), s.centre_m.y()}},
           {"area_m2", area},
           {"seen_fraction", fraction},
           {"ring_in_view", rec.ring_in_view},
           {"target", s.target_desk_id},
           {"reason",
            {{"rule", "searched-fraction"},
             {"detail", "enough of the desk top was seen from above"},
             {"value", fraction},
             {"threshold", options.searched_fraction}}}});
    decide_now = true;
    decide_reason = DecisionTrigger::kDeskSearched;
  }
}

void RobotAgent::Impl::refresh_labels() {
  if (!labels_dirty || grid.size() == 0) return;
  labels.set_occupancy(grid, nav_states);
  labels.set_frontiers(pipeline.frontiers().frontiers());
  tracker.write_to(labels);
  labels.clear_coverage(mapping::kSeenByRobot);
  std::map<int, const perception::Desk*> by_id;
  for (const perception::Desk& d : desks) by_id[d.id] = &d;
  const auto& ids = labels.desk_ids();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] == 0) continue;
    const auto it = by_id.find(ids[i]);
    if (it == by_id.end()) continue;
    const DeskRecord& rec = desk_records[ids[i]];
    const Cell c = grid.cell_at(i);
    // A searched or abandoned desk is covered as a whole: the planner leaves it.
    if (rec.searched || rec.abandoned ||
        top_z.at(c) >= static_cast<float>(it->second->top_height_m - 0.06))
      labels.add_coverage(c, mapping::kSeenByRobot);
  }
  labels_dirty = false;
}

}  // namespace coseek::robot
