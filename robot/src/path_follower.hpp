#pragma once
// The robot's path (private header): a travel-time path on its inflated grid, the cells it
// crosses (to notice when the map shows it blocked), and driving along it under speed and
// turn-rate limits. The path, its progress and its cells change only together.

#include <cstddef>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/grid2.hpp"
#include "coseek/geometry/pose.hpp"
#include "coseek/geometry/travel_time_field.hpp"

namespace coseek::robot {

class PathFollower {
 public:
  // move() skips waypoints within this of the robot and drives straight to the next one.
  static constexpr double kWaypointReachedM = 0.05;

  // A path from `from` to `goal` on `speeds` (the inflated map of `grid`); false, and no path, when
  // there is none. From inside an inflated obstacle it first leads to the nearest passable cell.
  bool plan(const geometry::Grid2& grid, const geometry::SpeedMap& speeds,
            const Eigen::Vector2d& from, const Eigen::Vector2d& goal);
  void clear();

  [[nodiscard]] bool empty() const { return path_.empty(); }
  // Waypoints remain ahead.
  [[nodiscard]] bool active() const { return !path_.empty() && index_ < path_.size(); }
  // Every waypoint reached (the path is still held until cleared).
  [[nodiscard]] bool finished() const { return !path_.empty() && index_ >= path_.size(); }
  // A cell ahead that was passable when the path was planned is blocked now.
  [[nodiscard]] bool blocked(const geometry::Grid2& grid, const geometry::SpeedMap& speeds,
                             const Eigen::Vector2d& position) const;

  // Drives `pose` along the path with `budget_m` of travel and `turn_budget_rad` of turning (a
  // heading error over kTurnInPlaceRad turns in place first), adding each stretch to
  // `odometer_m`. True when the next stretch would enter a blocked cell: the path is cleared.
  bool drive(geometry::Pose2& pose, double& odometer_m, double budget_m, double turn_budget_rad,
             const geometry::Grid2& grid, const geometry::SpeedMap& speeds);

 private:
  static constexpr double kTurnInPlaceRad = 0.35;

  void record_cells(const geometry::Grid2& grid, const geometry::SpeedMap& speeds,
                    const Eigen::Vector2d& from);

  std::vector<Eigen::Vector2d> path_;  // remaining waypoints to the goal
  std::size_t index_ = 0;
  // Cells the path crosses (segment index, grid index) that were passable when it was planned,
  // and those that were not (the planner's shortcut grazes a blocked corner): only the former
  // can show the path blocked.
  std::vector<std::pair<std::size_t, std::size_t>> cells_;
  std::vector<std::size_t> grazed_;
};

}  // namespace coseek::robot
