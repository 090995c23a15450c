// Occlusion in the voxel map for the viewpoint gain (thesis 3.4, Miake et al.): a box between the
// camera and half a desk hides exactly that half; the desk's own top voxels hide nothing; random
// voxel boxes against an exact segment-box test; the planner's gain uses the same count.

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "coseek/core/random.hpp"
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
  return testing::voxel_map("action_planning_voxel", occupied, free);
}

// The test office of action_planning_test.cpp: 10 m x 10 m at 0.1 m, walls round it, one desk
// x 4..6, y 4..5 (desk id 1; its cells occupied, the laser sees its legs).
struct Office {
  geometry::Grid2 grid;
  mapping::LabelMap map;
  // `shift_m` moves the grid (and so the cell centres) off the voxel boundaries.
  explicit Office(double shift_m = 0.0)
      : grid(shifted(geometry::Grid2::covering({0.0, 0.0}, {10.0, 10.0}, 0.1), shift_m)),
        map(grid) {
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
  static geometry::Grid2 shifted(geometry::Grid2 g, double d) {
    g.origin_x += d;
    g.origin_y += d;
    return g;
  }
  [[nodiscard]] bool is_desk(const Cell& c) const {
    const Eigen::Vector2d p = grid.center_of(c);
    return p.x() > 4.0 && p.x() < 6.0 && p.y() > 4.0 && p.y() < 5.0;
  }
  // Flags the desk cells whose centre satisfies `pred` as seen by the robot.
  template <class Pred>
  void see(Pred pred) {
    for (std::size_t i = 0; i < grid.size(); ++i) {
      const Cell c = grid.cell_at(i);
      if (map.desk_id(c) == 1 && pred(grid.center_of(c)))
        map.add_coverage(c, mapping::kSeenByRobot);
    }
  }
};

ActionPlanningOptions wide_view() {
  ActionPlanningOptions o;
  o.max_view_range_m = 6.0;  // the whole desk in range from the test viewpoints
  return o;
}

const Eigen::Vector2d kSouth{5.0, 1.5};  // looking north at the desk
constexpr double kNorth = geometry::kPi / 2.0;
constexpr double kTilt = -0.3;

TEST(ActionPlanningVoxels, EmptyVoxelMapSeesWhatTheOpenGridSees) {
  Office o;
  const auto opt = wide_view();
  const auto empty = voxel_map({});
  const std::size_t grid_count = visible_unseen_cells(o.map, kSouth, kNorth, kTilt, 1, opt);
  EXPECT_EQ(grid_count, 200u);  // every desk cell is in the frustum from here
  EXPECT_EQ(visible_unseen_cells(o.map, kSouth, kNorth, kTilt, 1, opt, &empty), grid_count);
  // Unknown voxels block only when asked to: with nothing known, nothing is seen.
  ActionPlanningOptions strict = opt;
  strict.unknown_voxels_block = true;
  EXPECT_EQ(visible_unseen_cells(o.map, kSouth, kNorth, kTilt, 1, strict, &empty), 0u);
  // Known free space all the way lets the view through again.
  const auto carved = voxel_map({}, {box_m({2.0, 0.5, 0.5}, {8.0, 6.0, 1.5})});
  EXPECT_EQ(visible_unseen_cells(o.map, kSouth, kNorth, kTilt, 1, strict, &carved), grid_count);
}

TEST(ActionPlanningVoxels, BoxBetweenCameraAndHalfTheDeskHidesExactlyThatHalf) {
  Office o;
  const auto opt = wide_view();
  // A 2 m x 0.2 m x 1.5 m box south of the desk's west half (x 3..5, y 3.0..3.2): every ray from
  // (5, 1.5) to a desk cell west of x = 5 crosses it (x between 4.44 and 4.98 at y = 3..3.2, the
  // ray at 0.87-0.9 m), no ray to the east half does.
  const auto voxels = voxel_map({box_m({3.0, 3.0, 0.0}, {5.0, 3.2, 1.5})});
  Office east = o;
  east.see([](const Eigen::Vector2d& p) { return p.x() < 5.0; });  // only the east half unseen
  Office west = o;
  west.see([](const Eigen::Vector2d& p) { return p.x() > 5.0; });
  const std::size_t east_open = visible_unseen_cells(east.map, kSouth, kNorth, kTilt, 1, opt);
  const std::size_t west_open = visible_unseen_cells(west.map, kSouth, kNorth, kTilt, 1, opt);
  ASSERT_EQ(east_open, 100u);
  ASSERT_EQ(west_open, 100u);
  EXPECT_EQ(visible_unseen_cells(o.map, kSouth, kNorth, kTilt, 1, opt, &voxels), east_open);
  EXPECT_EQ(visible_unseen_cells(east.map, kSouth, kNorth, kTilt, 1, opt, &voxels), east_open);
  EXPECT_EQ(visible_unseen_cells(west.map, kSouth, kNorth, kTilt, 1, opt, &voxels), 0u);
  // The 2D grid knows nothing of the box: without voxels the whole desk stays visible.
  EXPECT_EQ(visible_unseen_cells(o.map, kSouth, kNorth, kTilt, 1, opt), 200u);
}

TEST(ActionPlanningVoxels, TheDesksOwnTopDoesNotHideIt) {
  Office o;
  const auto opt = wide_view();
  // The desk top (upper surface at 0.72 m) occupies the voxel layer 0.70-0.75 m over the desk,
  // the legs the columns below; the ray ends one voxel above the top, in the free layer above.
  const auto voxels = voxel_map(
      {box_m({4.0, 4.0, 0.70}, {6.0, 5.0, 0.75}), box_m({4.0, 4.0, 0.0}, {4.05, 4.05, 0.70})});
  EXPECT_EQ(visible_unseen_cells(o.map, kSouth, kNorth, kTilt, 1, opt, &voxels), 200u);
  // A monitor on the desk (x 4.8..5.2, y 4.2..4.3, 0.75..1.2 m) hides the cells behind it.
  const auto monitor = voxel_map(
      {box_m({4.0, 4.0, 0.70}, {6.0, 5.0, 0.75}), box_m({4.8, 4.2, 0.75}, {5.2, 4.3, 1.2})});
  const std::size_t behind =
      200u - visible_unseen_cells(o.map, kSouth, kNorth, kTilt, 1, opt, &monitor);
  EXPECT_GT(behind, 0u);
  EXPECT_LT(behind, 40u);
}

// Exact segment / axis-aligned box intersection (slab method).
bool segment_hits(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const VoxelBox& box) {
  const Eigen::Vector3d lo = box.min_m(), hi = box.max_m(), d = b - a;
  double t0 = 0.0, t1 = 1.0;
  for (int ax = 0; ax < 3; ++ax) {
    if (d[ax] == 0.0) {
      if (a[ax] < lo[ax] || a[ax] > hi[ax]) return false;
      continue;
    }
    double tn = (lo[ax] - a[ax]) / d[ax], tf = (hi[ax] - a[ax]) / d[ax];
    if (tn > tf) std::swap(tn, tf);
    t0 = std::max(t0, tn);
    t1 = std::min(t1, tf);
    if (t0 > t1) return false;
  }
  return true;
}

TEST(ActionPlanningVoxels, MatchesAnExactSegmentBoxTestOnRandomBoxes) {
  ActionPlanningOptions opt;
  opt.max_view_range_m = 100.0;
  opt.horizontal_fov_rad = 2.0 * geometry::kPi + 0.1;  // every direction in the frustum
  opt.vertical_fov_rad = 2.0 * geometry::kPi;
  coseek::Rng rng(coseek::derive_seed(7, "voxel-occlusion-test"));
  auto u = [&](double lo, double hi) { return lo + (hi - lo) * coseek::uniform01(rng); };
  std::size_t hidden_total = 0;
  for (int trial = 0; trial < 12; ++trial) {
    Office o(0.013);  // desk-cell centres off the voxel faces: no ray ends on a box face
    std::vector<VoxelBox> boxes;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d lo(u(2.5, 7.0), u(2.0, 6.5), u(0.0, 1.0));
      const Eigen::Vector3d size(u(0.1, 1.0), u(0.1, 1.0), u(0.1, 0.8));
      boxes.push_back(box_m(lo, lo + size));
    }
    const auto voxels = voxel_map(boxes);
    // Camera away from the boxes (outside each one's footprint), off the lattice.
    Eigen::Vector2d p;
    bool inside = true;
    while (inside) {
      p = {u(1.0, 9.0), u(1.0, 9.0)};
      inside = false;
      for (const auto& b : boxes)
        inside = inside || (p.x() > b.min_m().x() - 0.1 && p.x() < b.max_m().x() + 0.1 &&
                            p.y() > b.min_m().y() - 0.1 && p.y() < b.max_m().y() + 0.1);
      inside = inside || (p.x() > 3.9 && p.x() < 6.1 && p.y() > 3.9 && p.y() < 5.1);
    }
    std::size_t expected = 0;
    for (std::size_t i = 0; i < o.grid.size(); ++i) {
      const Cell c = o.grid.cell_at(i);
      if (o.map.desk_id(c) != 1) continue;
      const Eigen::Vector2d q = o.grid.center_of(c);
      const Eigen::Vector3d a(p.x(), p.y(), opt.camera_height_m);
      const Eigen::Vector3d b(q.x(), q.y(), opt.desk_height_m + opt.voxel_clearance_m);
      bool hit = false;
      for (const auto& box : boxes) hit = hit || segment_hits(a, b, box);
      expected += hit ? 0 : 1;
    }
    hidden_total += 200 - expected;
    EXPECT_EQ(visible_unseen_cells(o.map, p, 0.0, 0.0, 1, opt, &voxels), expected)
        << "trial " << trial << " camera " << p.transpose();
  }
  EXPECT_GT(hidden_total, 0u);  // the boxes did hide something
}

TEST(ActionPlanningVoxels, PlannerGainCountsTheVoxelOcclusion) {
  Office o;
  const auto voxels = voxel_map({box_m({3.0, 3.0, 0.0}, {5.0, 3.2, 1.5})});
  PlanningInput in{&o.map, {}, {2.0, 2.0}, nullptr, &voxels};
  const auto a = plan_action(in);
  ASSERT_EQ(a.kind, ActionKind::kObjectExploration);
  EXPECT_GT(a.stats.rays_cast, 0u);
  EXPECT_EQ(a.visible_cells,
            visible_unseen_cells(o.map, a.position_m, a.yaw_rad, a.tilt_rad, 1, {}, &voxels));
  EXPECT_NE(a.reason.detail.find("voxel map"), std::string::npos);
  // The bound stays exact with voxel occlusion.
  ActionPlanningOptions without;
  without.prune = false;
  const auto b = plan_action(in, without);
  EXPECT_EQ(a.position_m, b.position_m);
  EXPECT_EQ(a.yaw_rad, b.yaw_rad);
  EXPECT_EQ(a.tilt_rad, b.tilt_rad);
  EXPECT_EQ(a.gain, b.gain);
  // A box wall round the whole desk (1.5 m high, 0.3 m out) hides it from every candidate: the
  // planner falls back (no frontier given: nothing to do) where the grid alone would not.
  const auto walled =
      voxel_map({box_m({3.5, 3.5, 0.0}, {6.5, 3.7, 1.5}), box_m({3.5, 5.3, 0.0}, {6.5, 5.5, 1.5}),
                 box_m({3.5, 3.7, 0.0}, {3.7, 5.3, 1.5}), box_m({6.3, 3.7, 0.0}, {6.5, 5.3, 1.5})});
  PlanningInput boxed{&o.map, {}, {2.0, 2.0}, nullptr, &walled};
  EXPECT_EQ(plan_action(boxed).kind, ActionKind::kNone);
  EXPECT_EQ(plan_action({&o.map, {}, {2.0, 2.0}, nullptr}).kind, ActionKind::kObjectExploration);
}

}  // namespace
}  // namespace coseek::reasoning
