#include "path_follower.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "coseek/geometry/angles.hpp"
#include "coseek/geometry/grid_ray.hpp"

namespace coseek::robot {
namespace {

using geometry::Cell;

double clamp_step(double value, double max_step) { return std::clamp(value, -max_step, max_step); }

// The nearest passable cell within 0.6 m of `start` (a robot inside an inflated obstacle seen
// close by leaves it first).
std::optional<Cell> nearest_passable(const geometry::Grid2& grid, const geometry::SpeedMap& speeds,
                                     const Cell& start) {
  const int r = static_cast<int>(std::ceil(0.6 / grid.resolution));
  double best = std::numeric_limits<double>::infinity();
  std::optional<Cell> pick;
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) {
      const Cell c{start.x + dx, start.y + dy};
      if (!speeds.passable(c)) continue;
      const double d = std::hypot(dx, dy);
      if (d < best) {
        best = d;
        pick = c;
      }
    }
  return pick;
}

}  // namespace

void PathFollower::clear() {
  path_.clear();
  index_ = 0;
  cells_.clear();
  grazed_.clear();
}

bool PathFollower::plan(const geometry::Grid2& grid, const geometry::SpeedMap& speeds,
                        const Eigen::Vector2d& from, const Eigen::Vector2d& goal) {
  clear();
  if (grid.size() == 0) return false;
  Eigen::Vector2d start = from;
  std::vector<Eigen::Vector2d> prefix;
  const auto sc = grid.cell_in_grid(start);
  if (!sc) return false;
  if (!speeds.passable(*sc)) {
    const std::optional<Cell> pick = nearest_passable(grid, speeds, *sc);
    if (!pick) return false;
    start = grid.center_of(*pick);
    prefix.push_back(start);
  }
  geometry::FieldSources src;
  src.points.push_back(goal);
  geometry::TravelTimeOptions to;
  to.stop_at_cells.push_back(grid.cell_of(start));
  to.crop_to_passable = true;  // solved once per plan, never updated
  const geometry::TravelTimeField field(speeds, src, to);
  const auto p = field.path_from(start);
  if (!p) return false;
  path_ = prefix;
  path_.insert(path_.end(), p->begin(), p->end());
  // drive() skips waypoints within kWaypointReachedM of the robot and drives straight to the next
  // one: drop them here, so that the segments checked below are the ones it drives (else the
  // straight line to the next waypoint can cut a blocked corner no planned segment crosses, and
  // the same plan is blocked again at every step).
  std::size_t skip = 0;
  while (skip + 1 < path_.size() && (path_[skip] - from).norm() < kWaypointReachedM) ++skip;
  path_.erase(path_.begin(), path_.begin() + static_cast<std::ptrdiff_t>(skip));
  index_ = 0;
  record_cells(grid, speeds, from);
  return true;
}

void PathFollower::record_cells(const geometry::Grid2& grid, const geometry::SpeedMap& speeds,
                                const Eigen::Vector2d& from) {
  cells_.clear();
  grazed_.clear();
  Eigen::Vector2d a = from;
  for (std::size_t k = 0; k < path_.size(); ++k) {
    for (const Cell& c : geometry::cells_on_segment(grid, a, path_[k])) {
      if (!grid.contains(c)) continue;
      if (speeds.passable(c))
        cells_.emplace_back(k, grid.index(c));
      else
        grazed_.push_back(grid.index(c));
    }
    a = path_[k];
  }
  std::sort(grazed_.begin(), grazed_.end());
}

bool PathFollower::blocked(const geometry::Grid2& grid, const geometry::SpeedMap& speeds,
                           const Eigen::Vector2d& position) const {
  if (!active() || grid.size() == 0) return false;
  for (const auto& [segment, index] : cells_) {
    // Segment k leads to path[k]; the ones behind the robot no longer matter.
    if (segment < index_) continue;
    const Cell c = grid.cell_at(index);
    // The robot's own cell may lie in the inflation of an obstacle seen next to it.
    if ((grid.center_of(c) - position).norm() < 2.0 * grid.resolution) continue;
    if (!speeds.passable(c)) return true;
  }
  return false;
}

bool PathFollower::drive(geometry::Pose2& pose, double& odometer_m, double budget_m,
                         double turn_budget_rad, const geometry::Grid2& grid,
                         const geometry::SpeedMap& speeds) {
  while (budget_m > 0.0 && index_ < path_.size()) {
    const Eigen::Vector2d wp = path_[index_];
    const Eigen::Vector2d d = wp - pose.position();
    const double dist = d.norm();
    if (dist < kWaypointReachedM) {
      ++index_;
      continue;
    }
    const double heading = std::atan2(d.y(), d.x());
    const double err = geometry::angle_difference(heading, pose.yaw);
    const double turn = clamp_step(err, turn_budget_rad);
    pose.yaw = geometry::wrap_angle(pose.yaw + turn);
    turn_budget_rad -= std::abs(turn);
    if (std::abs(err) - std::abs(turn) > kTurnInPlaceRad) break;  // still turning in place
    const double step = std::min(budget_m, dist);
    const Eigen::Vector2d next = pose.position() + step * d / dist;
    const auto c = grid.cell_in_grid(next);
    const auto here = grid.cell_in_grid(pose.position());
    // Never into a cell the inflated map blocks (unless already inside one and leaving it).
    const bool grazed = c && std::binary_search(grazed_.begin(), grazed_.end(), grid.index(*c));
    if (!c || (!speeds.passable(*c) && !grazed && here && speeds.passable(*here))) {
      clear();
      return true;
    }
    pose.x = next.x();
    pose.y = next.y();
    odometer_m += step;
    budget_m -= step;
  }
  return false;
}

}  // namespace coseek::robot
