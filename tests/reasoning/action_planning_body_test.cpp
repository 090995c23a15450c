// The robot's body against its voxel map (mapping::VoxelBodyChecker, FCL): random voxel boxes
// against a brute-force cylinder-cube test over the tree's occupied leaves, and viewpoint
// candidates under an overhang the laser plane cannot see rejected by plan_action.

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/mapping/voxel_body.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/reasoning/action_planning.hpp"
#include "voxel_boxes.hpp"

namespace coseek::reasoning {
namespace {

namespace fs = std::filesystem;
using geometry::Cell;

using namespace coseek::reasoning::testing;  // NOLINT: the voxel boxes

// A voxel map of boxes (voxel_boxes.hpp) in this test's folder.
mapping::VoxelMap voxel_map(const std::vector<VoxelBox>& occupied,
                            const std::vector<VoxelBox>& free = {}) {
  return testing::voxel_map("action_planning_body", occupied, free);
}

// Brute force: the signed margin by which the body at xy misses every occupied leaf cube whose
// height range overlaps the body's (negative: it touches one); leaves of any size.
double body_margin(const mapping::VoxelMap& map, const mapping::VoxelBodyOptions& body,
                   const Eigen::Vector2d& xy) {
  double margin = std::numeric_limits<double>::infinity();
  const octomap::OcTree& tree = map.tree();
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const double h = 0.5 * it.getSize();
    const Eigen::Vector3d c(it.getX(), it.getY(), it.getZ());
    const double z_gap = std::max(c.z() - h - body.top_z_m, body.bottom_z_m - (c.z() + h));
    const double dx = std::max(std::abs(xy.x() - c.x()) - h, 0.0);
    const double dy = std::max(std::abs(xy.y() - c.y()) - h, 0.0);
    const double xy_gap = std::hypot(dx, dy) - body.radius_m;
    margin = std::min(margin, std::max(z_gap, xy_gap));
  }
  return margin;
}

TEST(VoxelBody, MatchesABruteForceCylinderCubeTestOnRandomBoxes) {
  coseek::Rng rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const mapping::VoxelBodyOptions body;  // r 0.215 m, z 0.35-1.0 m
  int collisions = 0, misses = 0;
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<VoxelBox> boxes;
    for (int b = 0; b < 6; ++b) {
      const Eigen::Vector3d lo(4.0 * u(rng), 4.0 * u(rng), 1.4 * u(rng));
      const Eigen::Vector3d size(0.05 + 0.6 * u(rng), 0.05 + 0.6 * u(rng), 0.05 + 0.4 * u(rng));
      boxes.push_back(box_m(lo, lo + size));
    }
    // Observed free space around them: free leaves never collide.
    const auto map = voxel_map(boxes, {box_m({-0.5, -0.5, 0.0}, {4.5, 4.5, 1.5})});
    const mapping::VoxelBodyChecker checker(map, body);
    for (int k = 0; k < 300; ++k) {
      const Eigen::Vector2d xy(-0.3 + 4.6 * u(rng), -0.3 + 4.6 * u(rng));
      const double m = body_margin(map, body, xy);
      if (std::abs(m) < 1e-6) continue;  // touching: either answer is right
      EXPECT_EQ(checker.collides(xy), m < 0.0)
          << "trial " << trial << " at " << xy.transpose() << " margin " << m;
      (m < 0.0 ? collisions : misses) += 1;
    }
  }
  // Both outcomes were exercised.
  EXPECT_GT(collisions, 100);
  EXPECT_GT(misses, 100);
}

TEST(VoxelBody, UnknownSpaceAndVoxelsOutsideTheBodysHeightDoNotCollide) {
  // A floor slab (0-0.05 m, below the body's 0.35 m) and a board at 1.20-1.25 m (above its 1.0 m
  // top): the body fits under the board; a board at 0.70-0.75 m (a desk top) it does not.
  const auto map = voxel_map(
      {box_m({0.0, 0.0, 0.0}, {3.0, 3.0, 0.05}), box_m({1.0, 1.0, 1.2}, {2.0, 2.0, 1.25})});
  const mapping::VoxelBodyChecker checker(map);
  EXPECT_FALSE(checker.collides({1.5, 1.5}));
  EXPECT_FALSE(checker.collides({10.0, 10.0}));  // nothing mapped there
  const auto desk = voxel_map({box_m({1.0, 1.0, 0.7}, {2.0, 2.0, 0.75})});
  const mapping::VoxelBodyChecker at_desk(desk);
  EXPECT_TRUE(at_desk.collides({1.5, 1.5}));
  EXPECT_TRUE(at_desk.collides({0.8, 1.5}));    // 0.2 m from the edge, within the 0.215 m radius
  EXPECT_FALSE(at_desk.collides({0.75, 1.5}));  // 0.25 m from it
  EXPECT_THROW(mapping::VoxelBodyChecker(desk, {0.0, 0.35, 1.0}), Error);
  EXPECT_THROW(mapping::VoxelBodyChecker(desk, {0.2, 1.0, 0.35}), Error);
}

// The test office of action_planning_test.cpp: 10 m x 10 m at 0.1 m, walls round it, one desk
// x 4..6, y 4..5 (desk id 1, its cells occupied). Nothing else is in the laser's plane.
struct Office {
  geometry::Grid2 grid = geometry::Grid2::covering({0.0, 0.0}, {10.0, 10.0}, 0.1);
  mapping::LabelMap map{grid};
  Office() {
    std::vector<std::uint8_t> states(grid.size(),
                                     static_cast<std::uint8_t>(mapping::CellState::kFree));
    for (int y = 0; y < grid.height; ++y) {
      for (int x = 0; x < grid.width; ++x) {
        const bool wall = x == 0 || y == 0 || x == grid.width - 1 || y == grid.height - 1;
        if (wall || is_desk({x, y}))
          states[grid.index({x, y})] = static_cast<std::uint8_t>(mapping::CellState::kOccupied);
      }
    }
    map.set_occupancy(grid, states);
    for (int y = 0; y < grid.height; ++y)
      for (int x = 0; x < grid.width; ++x)
        if (is_desk({x, y})) map.set_desk_id({x, y}, 1);
  }
  [[nodiscard]] bool is_desk(const Cell& c) const {
    const Eigen::Vector2d p = grid.center_of(c);
    return p.x() > 4.0 && p.x() < 6.0 && p.y() > 4.0 && p.y() < 5.0;
  }
};

TEST(ActionPlanningBody, AViewpointUnderAnOverhangIsRejected) {
  Office o;
  // Without a body check the chosen viewpoint stands wherever the laser plane is free.
  const PlanningInput plain{&o.map, {}, {2.0, 2.0}};
  const PlannedAction a = plan_action(plain);
  ASSERT_EQ(a.kind, ActionKind::kObjectExploration);
  const Eigen::Vector3d p(a.position_m.x(), a.position_m.y(), 0.0);
  // A wall-mounted board (0.80-0.85 m, on posts the laser does not see) right over it.
  const auto board =
      voxel_map({box_m(p - Eigen::Vector3d(0.3, 0.3, -0.8), p + Eigen::Vector3d(0.3, 0.3, 0.85))});
  const mapping::VoxelBodyChecker body(board);
  ASSERT_TRUE(body.collides(a.position_m));
  PlanningInput checked = plain;
  checked.footprint = &body;
  const PlannedAction b = plan_action(checked);
  ASSERT_EQ(b.kind, ActionKind::kObjectExploration);
  EXPECT_GT((b.position_m - a.position_m).norm(), 0.1);
  EXPECT_FALSE(body.collides(b.position_m));
  // Ground truth from the board's geometry: the body's disc stays clear of it.
  const Eigen::Vector2d d = (b.position_m - a.position_m).cwiseAbs();
  EXPECT_GT(std::max(d.x(), d.y()), 0.3 + mapping::VoxelBodyOptions{}.radius_m - 1e-9);
  EXPECT_GT(b.stats.rejected_footprint, a.stats.rejected_footprint);
  // The same board at 1.2 m passes over the 1.0 m body: the first choice stands.
  const auto high =
      voxel_map({box_m(p - Eigen::Vector3d(0.3, 0.3, -1.2), p + Eigen::Vector3d(0.3, 0.3, 1.25))});
  const mapping::VoxelBodyChecker under_high(high);
  checked.footprint = &under_high;
  const PlannedAction c = plan_action(checked);
  EXPECT_EQ(c.position_m, a.position_m);
  EXPECT_EQ(c.yaw_rad, a.yaw_rad);
}

TEST(ActionPlanningBody, AFrontierGoalUnderADeskTopIsNotChosen) {
  // No desk left to view (the desk seen): frontier exploration. The nearest frontier cells lie
  // under a desk top whose legs only the laser sees; the goal must be a frontier cell where the
  // body fits.
  Office o;
  for (std::size_t i = 0; i < o.grid.size(); ++i)
    if (o.map.desk_id(o.grid.cell_at(i)) == 1)
      o.map.add_coverage(o.grid.cell_at(i), mapping::kSeenByRobot);
  mapping::Frontier f;
  f.id = 7;
  for (int x = 10; x <= 40; ++x) f.cells.push_back({x, 80});  // x 1.05-4.05 m at y 8.05 m
  f.length_m = 0.1 * static_cast<double>(f.cells.size());
  f.centroid_world = {2.55, 8.05};
  const PlanningInput plain{&o.map, {f}, {1.0, 6.0}};
  const PlannedAction a = plan_action(plain);
  ASSERT_EQ(a.kind, ActionKind::kFrontierExploration);
  // A desk top (0.70-0.75 m) over the first 1.2 m of the frontier, nearest the robot.
  const auto top = voxel_map({box_m({0.8, 7.7, 0.7}, {2.2, 8.4, 0.75})});
  const mapping::VoxelBodyChecker body(top);
  ASSERT_TRUE(body.collides(a.position_m));
  PlanningInput checked = plain;
  checked.footprint = &body;
  const PlannedAction b = plan_action(checked);
  ASSERT_EQ(b.kind, ActionKind::kFrontierExploration);
  EXPECT_FALSE(body.collides(b.position_m));
  EXPECT_GE(b.position_m.x(), 2.2 + mapping::VoxelBodyOptions{}.radius_m - 1e-9);
}

}  // namespace
}  // namespace coseek::reasoning
