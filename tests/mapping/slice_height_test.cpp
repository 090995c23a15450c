#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "coseek/core/random.hpp"
#include "coseek/mapping/height_slice.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/perception/depth_to_cloud.hpp"
#include "mapping/voxel_synthetic.hpp"

namespace coseek::mapping {
namespace {

using geometry::Cell;
using geometry::Grid2;

// Points on a horizontal rectangle [x0, x1) x [y0, y1) at height z, 1 cm apart, off the grid.
std::vector<Eigen::Vector3f> surface(double x0, double x1, double y0, double y1, double z) {
  std::vector<Eigen::Vector3f> pts;
  for (double x = x0 + 0.005; x < x1; x += 0.01) {
    for (double y = y0 + 0.005; y < y1; y += 0.01) {
      pts.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    }
  }
  return pts;
}

void expect_same(const HeightSlice& a, const HeightSlice& b) {
  const Grid2& g = a.grid();
  for (std::size_t i = 0; i < g.size(); ++i) {
    const Cell c = g.cell_at(i);
    ASSERT_EQ(a.occupied_voxels(c), b.occupied_voxels(c)) << c.x << "," << c.y;
    ASSERT_EQ(a.observed_voxels(c), b.observed_voxels(c)) << c.x << "," << c.y;
    ASSERT_EQ(a.state(c), b.state(c));
  }
}

TEST(HeightSlice, BandCoversVoxelCentresWithinLimits) {
  const HeightSlice slice(Grid2::covering({0, 0}, {1, 1}, 0.05), 0.05);
  // Centres 0.575 ... 0.875 m: seven layers.
  EXPECT_EQ(slice.band_key_min(), 32768 + 11);
  EXPECT_EQ(slice.band_key_max(), 32768 + 17);
}

TEST(HeightSlice, DeskAppearsAtItsCellsAndShelfTopDoesNot) {
  // Desk top (0.70-0.72 m) over [1.0, 2.2) x [1.0, 1.7); shelf top (1.5 m) over [3.0, 3.4) x
  // [1.0, 2.0). Seen from above.
  VoxelMap map;
  const Grid2 grid = Grid2::covering({0.0, 0.0}, {4.0, 3.0}, 0.05);
  HeightSlice slice(grid, map.resolution_m());
  map.integrate(surface(1.0, 2.2, 1.0, 1.7, 0.71), {1.6, 1.35, 1.8});
  slice.update(map.last_changes());
  map.integrate(surface(3.0, 3.4, 1.0, 2.0, 1.5), {3.2, 1.5, 1.9});
  slice.update(map.last_changes());
  ASSERT_EQ(map.state_at({3.2, 1.5, 1.52}), VoxelState::kOccupied);
  ASSERT_EQ(map.state_at({1.6, 1.35, 0.71}), VoxelState::kOccupied);
  int desk_cells = 0;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const Cell c = grid.cell_at(i);
    const Eigen::Vector2d p = grid.center_of(c);
    const bool in_desk = p.x() > 1.0 && p.x() < 2.2 && p.y() > 1.0 && p.y() < 1.7;
    EXPECT_EQ(slice.occupied(c), in_desk) << p.transpose();
    desk_cells += in_desk;
    const bool in_shelf = p.x() > 3.0 && p.x() < 3.4 && p.y() > 1.0 && p.y() < 2.0;
    // Rays from above stop at the shelf top: its band below stays unknown.
    if (in_shelf) EXPECT_TRUE(slice.unknown(c)) << p.transpose();
    if (!in_desk && !in_shelf) EXPECT_TRUE(slice.unknown(c)) << p.transpose();
  }
  EXPECT_EQ(desk_cells, 24 * 14);
  const auto mask = slice.occupied_mask();
  EXPECT_EQ(std::count(mask.begin(), mask.end(), 1), 24 * 14);

  HeightSlice full(grid, map.resolution_m());
  full.recompute(map.tree());
  expect_same(slice, full);
}

TEST(HeightSlice, IncrementalUpdateEqualsFullRecomputation) {
  const auto boxes = test::synthetic_office();
  const auto k = perception::CameraIntrinsics::from_fov(96, 72, 58.0, 45.0);
  // Grid with a resolution and origin that differ from the voxels', and one matching them.
  for (const Grid2 grid :
       {Grid2::covering({-0.2, -0.2}, {6.2, 5.2}, 0.05), Grid2{0.013, -0.021, 0.1, 58, 49}}) {
    VoxelMap map;
    HeightSlice slice(grid, map.resolution_m());
    coseek::Rng rng(coseek::derive_seed(7, "slice-test-poses"));
    for (int frame = 0; frame < 14; ++frame) {
      const Eigen::Vector3d position(0.5 + 5.0 * coseek::uniform01(rng),
                                     0.5 + 4.0 * coseek::uniform01(rng),
                                     0.6 + 0.9 * coseek::uniform01(rng));
      const auto pose =
          test::look(position, 6.283 * coseek::uniform01(rng), -0.9 + 0.9 * coseek::uniform01(rng));
      const auto rgbd = test::render_boxes(boxes, k, pose, 0.01, static_cast<std::uint64_t>(frame));
      map.integrate(perception::depth_to_world_cloud(rgbd).points, pose.translation());
      const std::vector<Cell> before_changed = slice.last_changed_cells();
      HeightSlice previous = slice;
      slice.update(map.last_changes());
      HeightSlice full(grid, map.resolution_m());
      full.recompute(map.tree());
      expect_same(slice, full);
      // last_changed_cells() lists exactly the cells whose state differs from before.
      std::size_t differing = 0;
      for (std::size_t i = 0; i < grid.size(); ++i) {
        differing += previous.state(grid.cell_at(i)) != slice.state(grid.cell_at(i));
      }
      EXPECT_EQ(differing, slice.last_changed_cells().size());
    }
    int occupied = 0;
    for (std::size_t i = 0; i < grid.size(); ++i) occupied += slice.occupied(grid.cell_at(i));
    EXPECT_GT(occupied, 20);
  }
}

TEST(HeightSlice, FollowsAGrowingGrid) {
  const auto boxes = test::synthetic_office();
  const auto k = perception::CameraIntrinsics::from_fov(96, 72, 58.0, 45.0);
  const Grid2 small = Grid2::covering({0.0, 0.0}, {2.0, 2.0}, 0.05);
  const Grid2 large = Grid2::covering({-0.5, -0.5}, {6.5, 5.5}, 0.05);
  VoxelMap map;
  HeightSlice growing(small, map.resolution_m());
  HeightSlice reference(large, map.resolution_m());
  int frame = 0;
  for (const auto& pose : test::synthetic_tour(6)) {
    const auto rgbd = test::render_boxes(boxes, k, pose, 0.005, static_cast<std::uint64_t>(frame));
    map.integrate(perception::depth_to_world_cloud(rgbd).points, pose.translation());
    growing.update(map.last_changes());
    reference.update(map.last_changes());
    if (++frame == 3) growing.set_grid(large, map.tree());
  }
  EXPECT_EQ(growing.grid(), large);
  expect_same(growing, reference);
}

TEST(HeightSlice, RecomputeAfterLoadingMatchesTheIncrementalSlice) {
  VoxelMap map;
  const Grid2 grid = Grid2::covering({0.0, 0.0}, {4.0, 3.0}, 0.05);
  HeightSlice slice(grid, map.resolution_m());
  map.integrate(surface(1.0, 2.2, 1.0, 1.7, 0.71), {1.6, 1.35, 1.8});
  slice.update(map.last_changes());
  map.integrate(surface(0.5, 3.5, 0.5, 2.5, 0.6), {2.0, 1.5, 1.2});
  slice.update(map.last_changes());
  const char* root = std::getenv("COSEEK_TEST_TMP");
  const std::filesystem::path dir =
      std::filesystem::path(root != nullptr ? root : "/tmp") / "height_slice";
  std::filesystem::create_directories(dir);
  for (const char* name : {"slice.bt", "slice.ot"}) {
    map.save(dir / name);
    const VoxelMap loaded = VoxelMap::load(dir / name);
    HeightSlice from_file(grid, loaded.resolution_m());
    from_file.recompute(loaded.tree());
    expect_same(slice, from_file);
  }
}

}  // namespace
}  // namespace coseek::mapping
