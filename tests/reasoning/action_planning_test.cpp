// Action planning (thesis 3.4): Object Exploration while uncovered desk surface remains, Frontier
// Exploration after, never a frontier in the person's area; the pruning bound is exact.

#include "coseek/reasoning/action_planning.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace coseek::reasoning {
namespace {

using geometry::Cell;

struct Office {
  geometry::Grid2 grid = geometry::Grid2::covering({0.0, 0.0}, {10.0, 10.0}, 0.1);
  mapping::LabelMap map{grid};
  std::vector<mapping::Frontier> frontiers;
  Office() {
    std::vector<std::uint8_t> states(grid.size(),
                                     static_cast<std::uint8_t>(mapping::CellState::kFree));
    for (int y = 0; y < grid.height; ++y) {
      for (int x = 0; x < grid.width; ++x) {
        const Eigen::Vector2d c = grid.center_of({x, y});
        const bool wall = x == 0 || y == 0 || x == grid.width - 1 || y == grid.height - 1;
        const bool desk = c.x() > 4.0 && c.x() < 6.0 && c.y() > 4.0 && c.y() < 5.0;
        if (wall || desk)
          states[grid.index({x, y})] = static_cast<std::uint8_t>(mapping::CellState::kOccupied);
      }
    }
    map.set_occupancy(grid, states);
    for (int y = 0; y < grid.height; ++y) {
      for (int x = 0; x < grid.width; ++x) {
        const Eigen::Vector2d c = grid.center_of({x, y});
        if (c.x() > 4.0 && c.x() < 6.0 && c.y() > 4.0 && c.y() < 5.0) map.set_desk_id({x, y}, 1);
      }
    }
    frontiers.push_back(frontier(1, 15, 25, 85));  // x 1.5..2.5 at y = 8.5
    frontiers.push_back(frontier(2, 75, 85, 85));  // x 7.5..8.5 at y = 8.5
  }
  mapping::Frontier frontier(int id, int x0, int x1, int y) const {
    mapping::Frontier f;
    f.id = id;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (int x = x0; x < x1; ++x) {
      f.cells.push_back({x, y});
      sum += grid.center_of({x, y});
    }
    f.centroid_world = sum / static_cast<double>(f.cells.size());
    f.length_m = f.cells.size() * grid.resolution;
    return f;
  }
  void flag_desk(std::uint8_t flag, double x_below = 1e9) {
    for (std::size_t i = 0; i < grid.size(); ++i) {
      const Cell c = grid.cell_at(i);
      if (map.desk_id(c) == 1 && grid.center_of(c).x() < x_below) map.add_coverage(c, flag);
    }
  }
  void flag_around(const Eigen::Vector2d& p, double r, std::uint8_t flag) {
    map.mark_disc(p, r, flag);
  }
  PlanningInput input(const Eigen::Vector2d& robot) const {
    return {&map, frontiers, robot, nullptr};
  }
};

TEST(ActionPlanning, ObjectExplorationWhileUnseenSurfaceRemains) {
  Office o;
  const auto a = plan_action(o.input({2.0, 2.0}));
  ASSERT_EQ(a.kind, ActionKind::kObjectExploration);
  EXPECT_EQ(a.target_id, 1);
  EXPECT_EQ(a.reason.thesis_section, "3.4");
  EXPECT_GT(a.visible_cells, 0u);
  // The gain is what the frustum sees, times the travel decay.
  EXPECT_EQ(a.visible_cells, visible_unseen_cells(o.map, a.position_m, a.yaw_rad, a.tilt_rad, 1));
  EXPECT_NEAR(a.gain, a.visible_cells * std::exp(-0.1 * a.travel_time_s), 1e-9);
  // The viewpoint is around the desk, on the 0.5 m lattice, and the footprint is free: no wall
  // or desk cell within the robot radius.
  const ActionPlanningOptions opt;
  for (std::size_t i = 0; i < o.grid.size(); ++i) {
    const Cell c = o.grid.cell_at(i);
    if (o.map.state(c) == mapping::CellState::kOccupied) {
      EXPECT_GT((o.grid.center_of(c) - a.position_m).norm(), opt.robot_radius_m);
    }
  }
  // Half the desk seen by the robot: the viewpoint now looks at the other half.
  o.flag_desk(mapping::kSeenByRobot, 5.0);
  const auto half = plan_action(o.input({2.0, 2.0}));
  ASSERT_EQ(half.kind, ActionKind::kObjectExploration);
  EXPECT_GT(half.visible_cells, 0u);
}

TEST(ActionPlanning, FrontierExplorationWhenDeskCovered) {
  Office o;
  // Half seen by the robot, the other half searched by the person (as estimated).
  o.flag_desk(mapping::kSeenByRobot, 5.0);
  o.flag_desk(mapping::kSearchedByPerson);
  const auto a = plan_action(o.input({2.0, 2.0}));
  ASSERT_EQ(a.kind, ActionKind::kFrontierExploration);
  EXPECT_EQ(a.target_id, 1);  // 6.5 m straight up; frontier 2 is farther
  EXPECT_EQ(a.stats.desks_with_unseen_surface, 0u);
  EXPECT_NEAR(a.travel_time_s, 6.55 / 0.5, 0.3);  // 6.55 m up to the cell (2.05, 8.55) at 0.5 m/s
}

TEST(ActionPlanning, DeskPredictedForThePersonIsLeftToIt) {
  Office o;
  // West half seen by the robot; the east half lies on the person's predicted route.
  o.flag_desk(mapping::kSeenByRobot, 5.0);
  for (std::size_t i = 0; i < o.grid.size(); ++i) {
    const Cell c = o.grid.cell_at(i);
    if (o.map.desk_id(c) == 1 && o.grid.center_of(c).x() > 5.0)
      o.map.add_coverage(c, mapping::kPredictedForPerson);
  }
  const auto a = plan_action(o.input({2.0, 2.0}));
  EXPECT_EQ(a.kind, ActionKind::kFrontierExploration);
  EXPECT_EQ(a.stats.desks_with_unseen_surface, 0u);
  // With the option off the predicted half is still the robot's to see, and only it counts.
  ActionPlanningOptions keep;
  keep.leave_predicted_desks = false;
  const auto b = plan_action(o.input({2.0, 2.0}), keep);
  ASSERT_EQ(b.kind, ActionKind::kObjectExploration);
  EXPECT_EQ(b.target_id, 1);
  EXPECT_GT(b.visible_cells, 0u);
  EXPECT_EQ(b.visible_cells,
            visible_unseen_cells(o.map, b.position_m, b.yaw_rad, b.tilt_rad, 1, keep));
  EXPECT_EQ(visible_unseen_cells(o.map, b.position_m, b.yaw_rad, b.tilt_rad, 1), 0u);
  // The prediction cleared (a new one replaces it): the east half is open again.
  o.map.clear_coverage(mapping::kPredictedForPerson);
  const auto c = plan_action(o.input({2.0, 2.0}));
  EXPECT_EQ(c.kind, ActionKind::kObjectExploration);
}

TEST(ActionPlanning, NeverAFrontierInsideThePersonsArea) {
  Office o;
  o.flag_desk(mapping::kSeenByRobot);
  // The person is predicted to go to frontier 1.
  o.flag_around({2.0, 8.5}, 0.8, mapping::kPredictedForPerson);
  const auto a = plan_action(o.input({2.0, 2.0}));
  ASSERT_EQ(a.kind, ActionKind::kFrontierExploration);
  EXPECT_EQ(a.target_id, 2);
  EXPECT_EQ(a.stats.frontiers_excluded, 1u);
  // And has walked past frontier 2 already: nothing is left.
  o.map.mark_path({{7.0, 8.5}, {9.0, 8.5}}, mapping::kPersonPath);
  const auto none = plan_action(o.input({2.0, 2.0}));
  EXPECT_EQ(none.kind, ActionKind::kNone);
  EXPECT_EQ(none.stats.frontiers_excluded, 2u);
  EXPECT_EQ(none.reason.rule, "nothing-to-do");
}

TEST(ActionPlanning, PruningNeverChangesTheViewpoint) {
  std::size_t pruned_total = 0;
  for (const Eigen::Vector2d& robot : {Eigen::Vector2d{2.0, 2.0}, Eigen::Vector2d{8.0, 7.0},
                                       Eigen::Vector2d{5.0, 1.0}, Eigen::Vector2d{1.5, 6.0}}) {
    for (double seen_below : {1e9, 4.7, 5.3}) {
      Office o;
      if (seen_below < 1e8) o.flag_desk(mapping::kSeenByRobot, seen_below);
      ActionPlanningOptions with;
      ActionPlanningOptions without;
      without.prune = false;
      const auto a = plan_action(o.input(robot), with);
      const auto b = plan_action(o.input(robot), without);
      ASSERT_EQ(a.kind, b.kind);
      EXPECT_EQ(a.position_m, b.position_m);
      EXPECT_EQ(a.yaw_rad, b.yaw_rad);
      EXPECT_EQ(a.tilt_rad, b.tilt_rad);
      EXPECT_EQ(a.gain, b.gain);
      EXPECT_EQ(b.stats.pruned, 0u);
      EXPECT_EQ(a.stats.evaluated + a.stats.pruned, b.stats.evaluated);
      pruned_total += a.stats.pruned;
    }
  }
  EXPECT_GT(pruned_total, 0u);  // the bound does skip work
}

TEST(ActionPlanning, ReachedViewpointsAreRecorded) {
  Office o;
  RobotSearchHistory h;
  const auto desk = plan_action(o.input({2.0, 2.0}));
  record_reached(h, desk);
  o.flag_desk(mapping::kSeenByRobot);
  const auto frontier = plan_action(o.input({2.0, 2.0}));
  record_reached(h, frontier);
  ASSERT_EQ(h.viewpoints.size(), 2u);
  EXPECT_EQ(h.viewpoints[0].kind, geometry::ViewpointKind::kDesk);
  EXPECT_EQ(h.viewpoints[0].id, 1);
  EXPECT_EQ(h.viewpoints[0].position, desk.position_m);
  EXPECT_EQ(h.viewpoints[1].kind, geometry::ViewpointKind::kFrontier);
  EXPECT_EQ(h.viewpoints[1].id, frontier.target_id);
}

}  // namespace
}  // namespace coseek::reasoning
