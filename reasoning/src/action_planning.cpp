#include "coseek/reasoning/action_planning.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "coseek/geometry/angles.hpp"
#include "coseek/geometry/error.hpp"
#include "coseek/geometry/grid_ray.hpp"
#include "coseek/geometry/travel_time_field.hpp"
#include "coseek/mapping/cell_state.hpp"

namespace coseek::reasoning {

using geometry::Cell;

const char* to_string(ActionKind k) {
  switch (k) {
    case ActionKind::kObjectExploration:
      return "object-exploration";
    case ActionKind::kFrontierExploration:
      return "frontier-exploration";
    case ActionKind::kNone:
      return "none";
  }
  return "?";
}

namespace {

constexpr std::uint8_t kCovered = mapping::kSeenByRobot | mapping::kSearchedByPerson;
constexpr std::uint8_t kPersonArea =
    mapping::kSearchedByPerson | mapping::kPredictedForPerson | mapping::kPersonPath;

std::vector<geometry::Occupancy> occupancy_of(const mapping::LabelMap& map) {
  std::vector<geometry::Occupancy> occ(map.states().size());
  for (std::size_t i = 0; i < occ.size(); ++i) {
    switch (static_cast<mapping::CellState>(map.states()[i])) {
      case mapping::CellState::kFree:
        occ[i] = geometry::Occupancy::kFree;
        break;
      case mapping::CellState::kOccupied:
        occ[i] = geometry::Occupancy::kOccupied;
        break;
      default:
        occ[i] = geometry::Occupancy::kUnknown;
    }
  }
  return occ;
}

// Unseen cells of each desk (desk id -> cells), ids ascending.
std::map<int, std::vector<Cell>> unseen_desk_cells(const mapping::LabelMap& map) {
  std::map<int, std::vector<Cell>> out;
  const auto& ids = map.desk_ids();
  const auto& cov = map.coverage_layer();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] == 0) continue;
    auto& v = out[ids[i]];  // every detected desk gets an entry
    if ((cov[i] & kCovered) == 0) v.push_back(map.grid().cell_at(i));
  }
  return out;
}

// Walls and unknown cells block the view; desk cells (below the camera) do not.
bool sees(const mapping::LabelMap& map, const Eigen::Vector2d& from, const Cell& target) {
  const auto& g = map.grid();
  for (const Cell& c : geometry::cells_on_segment(g, from, g.center_of(target))) {
    if (c == target) return true;
    if (!g.contains(c)) return false;
    const std::size_t i = g.index(c);
    if (map.desk_ids()[i] != 0) continue;
    const auto s = static_cast<mapping::CellState>(map.states()[i]);
    if (s != mapping::CellState::kFree) return false;
  }
  return true;
}

struct ViewedCell {
  double bearing_rad;
  double elevation_rad;
};

// The unseen cells in range and line of sight from a position, as directions.
std::vector<ViewedCell> in_sight(const mapping::LabelMap& map, const Eigen::Vector2d& p,
                                 const std::vector<Cell>& unseen, const ActionPlanningOptions& o) {
  std::vector<ViewedCell> out;
  const double dz = o.desk_height_m - o.camera_height_m;
  for (const Cell& c : unseen) {
    const Eigen::Vector2d q = map.grid().center_of(c);
    const double d = (q - p).norm();
    if (std::hypot(d, dz) > o.max_view_range_m) continue;
    if (!sees(map, p, c)) continue;
    out.push_back({geometry::bearing(p, q), std::atan2(dz, d)});
  }
  return out;
}

std::size_t count_in_frustum(const std::vector<ViewedCell>& cells, double yaw, double tilt,
                             const ActionPlanningOptions& o) {
  std::size_t n = 0;
  for (const auto& c : cells) {
    if (std::abs(geometry::angle_difference(c.bearing_rad, yaw)) > 0.5 * o.horizontal_fov_rad) {
      continue;
    }
    if (std::abs(c.elevation_rad - tilt) > 0.5 * o.vertical_fov_rad) continue;
    ++n;
  }
  return n;
}

std::size_t in_range_count(const geometry::Grid2& g, const Eigen::Vector2d& p,
                           const std::vector<Cell>& unseen, const ActionPlanningOptions& o) {
  const double dz = o.desk_height_m - o.camera_height_m;
  std::size_t n = 0;
  for (const Cell& c : unseen) {
    if (std::hypot((g.center_of(c) - p).norm(), dz) <= o.max_view_range_m) ++n;
  }
  return n;
}

}  // namespace

std::size_t visible_unseen_cells(const mapping::LabelMap& map, const Eigen::Vector2d& position,
                                 double yaw_rad, double tilt_rad, int desk_id,
                                 const ActionPlanningOptions& options) {
  const auto unseen = unseen_desk_cells(map);
  auto it = unseen.find(desk_id);
  if (it == unseen.end()) return 0;
  return count_in_frustum(in_sight(map, position, it->second, options), yaw_rad, tilt_rad, options);
}

PlannedAction plan_action(const PlanningInput& input, const ActionPlanningOptions& o) {
  if (input.map == nullptr) throw Error("plan_action: no label map");
  if (!(o.candidate_spacing_m > 0.0) || !(o.yaw_step_rad > 0.0) || !(o.robot_speed_mps > 0.0)) {
    throw Error("plan_action: spacing, yaw step and speed must be positive");
  }
  const mapping::LabelMap& map = *input.map;
  const geometry::Grid2& g = map.grid();
  PlannedAction best;
  PlanningStats& st = best.stats;

  // The robot's travel times on the inflated grid: a cell is passable when the footprint fits.
  geometry::SpeedOptions so;
  so.nominal_speed_mps = o.robot_speed_mps;
  so.inflation_radius_m = o.robot_radius_m;
  const geometry::SpeedMap speeds(g, occupancy_of(map), so);
  geometry::FieldSources src;
  src.points.push_back(input.robot_m);
  const geometry::TravelTimeField field(speeds, src);

  // thesis 3.4: Object Exploration while a detected desk has surface neither agent covered.
  const auto unseen = unseen_desk_cells(map);
  double best_gain = 0.0;
  for (const auto& [desk_id, cells] : unseen) {
    if (cells.empty()) continue;
    ++st.desks_with_unseen_surface;
    Eigen::Vector2d lo = g.center_of(cells.front());
    Eigen::Vector2d hi = lo;
    for (const Cell& c : cells) {
      lo = lo.cwiseMin(g.center_of(c));
      hi = hi.cwiseMax(g.center_of(c));
    }
    // All the desk's cells (seen ones too) measure the distance to its surface.
    std::vector<Eigen::Vector2d> surface;
    for (std::size_t i = 0; i < map.desk_ids().size(); ++i) {
      if (map.desk_ids()[i] == desk_id) surface.push_back(g.center_of(g.cell_at(i)));
    }
    lo.array() -= o.max_desk_distance_m;
    hi.array() += o.max_desk_distance_m;
    const int nx = static_cast<int>(std::floor((hi.x() - lo.x()) / o.candidate_spacing_m)) + 1;
    const int ny = static_cast<int>(std::floor((hi.y() - lo.y()) / o.candidate_spacing_m)) + 1;
    for (int iy = 0; iy < ny; ++iy) {
      for (int ix = 0; ix < nx; ++ix) {
        const Eigen::Vector2d p = lo + o.candidate_spacing_m * Eigen::Vector2d(ix, iy);
        double dmin = std::numeric_limits<double>::infinity();
        for (const auto& q : surface) dmin = std::min(dmin, (q - p).norm());
        if (dmin < o.min_desk_distance_m || dmin > o.max_desk_distance_m) continue;
        ++st.candidate_positions;
        const auto cell = g.cell_in_grid(p);
        if (!cell || !speeds.passable(*cell) ||
            (input.footprint != nullptr && input.footprint->collides(p))) {
          ++st.rejected_footprint;
          continue;
        }
        const double t = field.time_at(p);
        if (!(t < geometry::kInfiniteTime)) {
          ++st.unreachable;
          continue;
        }
        const double decay = std::exp(-o.travel_decay_per_s * t);
        // Bound: every unseen cell in range visible. A candidate that cannot beat the best
        // strictly could not replace it (ties keep the first), so skipping never changes the
        // choice.
        if (o.prune && static_cast<double>(in_range_count(g, p, cells, o)) * decay <= best_gain) {
          ++st.pruned;
          continue;
        }
        ++st.evaluated;
        const auto sight = in_sight(map, p, cells, o);
        const int yaws = static_cast<int>(std::ceil(2.0 * geometry::kPi / o.yaw_step_rad - 1e-9));
        for (int k = 0; k < yaws; ++k) {
          const double yaw = geometry::wrap_angle(k * o.yaw_step_rad);
          for (double tilt : o.tilts_rad) {
            const std::size_t n = count_in_frustum(sight, yaw, tilt, o);
            const double gain = static_cast<double>(n) * decay;
            if (gain > best_gain) {
              best_gain = gain;
              best.kind = ActionKind::kObjectExploration;
              best.position_m = p;
              best.yaw_rad = yaw;
              best.tilt_rad = tilt;
              best.target_id = desk_id;
              best.travel_time_s = t;
              best.visible_cells = n;
              best.gain = gain;
            }
          }
        }
      }
    }
  }
  if (best.kind == ActionKind::kObjectExploration) {
    std::ostringstream d;
    d << "desk " << best.target_id << " has surface neither the robot saw nor the person "
      << "searched; the viewpoint sees " << best.visible_cells << " of its unseen cells after "
      << best.travel_time_s << " s";
    best.reason = {"object-exploration", "3.4", d.str(), {}, best.gain, o.travel_decay_per_s};
    return best;
  }

  // thesis 3.4: Frontier Exploration, the nearest reachable frontier outside the person's area.
  std::vector<std::uint8_t> person_area(g.size(), 0);
  {
    const int r = static_cast<int>(std::ceil(o.person_area_radius_m / g.resolution));
    const auto& cov = map.coverage_layer();
    for (std::size_t i = 0; i < cov.size(); ++i) {
      if ((cov[i] & kPersonArea) == 0) continue;
      const Cell c = g.cell_at(i);
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const Cell n{c.x + dx, c.y + dy};
          if (!g.contains(n)) continue;
          if (std::hypot(dx, dy) * g.resolution <= o.person_area_radius_m) {
            person_area[g.index(n)] = 1;
          }
        }
      }
    }
  }
  std::vector<std::size_t> looked;
  double best_t = geometry::kInfiniteTime;
  for (std::size_t k = 0; k < input.frontiers.size(); ++k) {
    const auto& f = input.frontiers[k];
    if (f.cells.empty()) continue;
    std::size_t inside = 0;
    for (const Cell& c : f.cells) inside += g.contains(c) && person_area[g.index(c)] ? 1 : 0;
    if (static_cast<double>(inside) >= o.person_area_fraction * f.cells.size()) {
      ++st.frontiers_excluded;
      continue;
    }
    looked.push_back(k);
    // Its reachable cell of least travel time (the footprint must fit there).
    double tf = geometry::kInfiniteTime;
    Cell at{};
    for (const Cell& c : f.cells) {
      const double tc = field.time_at(c);
      if (tc < tf && (input.footprint == nullptr || !input.footprint->collides(g.center_of(c)))) {
        tf = tc;
        at = c;
      }
    }
    if (!(tf < geometry::kInfiniteTime)) {
      ++st.frontiers_unreachable;
      continue;
    }
    if (tf < best_t) {
      best_t = tf;
      best.kind = ActionKind::kFrontierExploration;
      best.position_m = g.center_of(at);
      best.yaw_rad = geometry::bearing(input.robot_m, f.centroid_world);
      best.tilt_rad = 0.0;
      best.target_id = f.id;
      best.travel_time_s = tf;
      best.gain = 0.0;
    }
  }
  std::ostringstream d;
  if (best.kind == ActionKind::kFrontierExploration) {
    d << (st.desks_with_unseen_surface == 0
              ? "no detected desk has uncovered surface"
              : "no reachable viewpoint sees the uncovered desk surface")
      << "; frontier " << best.target_id << " is the nearest reachable one outside the person's "
      << "area (" << st.frontiers_excluded << " excluded)";
    best.reason = {"frontier-exploration", "3.4", d.str(), looked, best.travel_time_s,
                   o.person_area_fraction};
  } else {
    d << "no uncovered desk surface in view and no reachable frontier outside the person's area ("
      << st.frontiers_excluded << " excluded, " << st.frontiers_unreachable << " unreachable)";
    best.reason = {"nothing-to-do", "3.4", d.str(), looked, std::nullopt, o.person_area_fraction};
  }
  return best;
}

void record_reached(RobotSearchHistory& history, const PlannedAction& action) {
  // thesis 4.4.1: every reached viewpoint is recorded as a desk or a frontier viewpoint.
  if (action.kind == ActionKind::kNone) return;
  history.viewpoints.push_back({action.position_m,
                                action.kind == ActionKind::kObjectExploration
                                    ? geometry::ViewpointKind::kDesk
                                    : geometry::ViewpointKind::kFrontier,
                                action.target_id});
}

}  // namespace coseek::reasoning
