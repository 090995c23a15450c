// The voxel map against plain OcTree::insertPointCloud on rendered frames of the office tour
// (fewer and smaller frames than `coseek bench mapping`, which checks 20 full frames).
#include <gtest/gtest.h>

#include <iostream>
#include <vector>

#include "coseek/core/random.hpp"
#include "coseek/mapping/height_slice.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/perception/depth_to_cloud.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensors.hpp"
#include "coseek/sim/tour.hpp"

namespace coseek::mapping {
namespace {

TEST(VoxelMapOffice, TourFramesAgreeWithInsertPointCloud) {
  const sim::Scene scene = sim::load_scene(sim::resolve_scene("office"));
  const sim::TourOptions tour_options;
  const sim::TourPlan plan = sim::plan_tour(scene, tour_options);
  ASSERT_FALSE(plan.trajectory.empty());
  sim::CameraOptions camera;
  camera.intrinsics = perception::CameraIntrinsics::from_fov(320, 240, 58.0, 45.0);
  const sim::Renderer renderer(sim::build_primitives(scene, sim::place_targets(scene, 1)), camera);
  coseek::Rng rng(coseek::derive_seed(3, "voxel-office-test"));

  VoxelMap ours;
  octomap::OcTree plain(ours.resolution_m());
  const geometry::Grid2 grid =
      geometry::Grid2::covering(scene.min_corner(), scene.max_corner(), 0.05);
  HeightSlice slice(grid, ours.resolution_m());
  constexpr int kFrames = 6;
  for (int i = 0; i < kFrames; ++i) {
    const double t = plan.trajectory.start_s() + plan.trajectory.duration_s() * (i + 0.5) / kFrames;
    const sim::TrajectorySample s = plan.trajectory.at(t);
    const auto pose = sim::camera_pose(s.base, s.pan_rad, s.tilt_rad, tour_options.head);
    const auto frame = renderer.render_rgbd(pose, t, rng);
    const auto cloud = perception::depth_to_world_cloud(frame);
    ASSERT_GT(cloud.size(), 1000u);
    ours.integrate(cloud.points, pose.translation());
    slice.update(ours.last_changes());
    octomap::Pointcloud pc;
    for (const auto& p : cloud.points) pc.push_back(p.x(), p.y(), p.z());
    const Eigen::Vector3d o = pose.translation();
    plain.insertPointCloud(pc,
                           octomap::point3d(static_cast<float>(o.x()), static_cast<float>(o.y()),
                                            static_cast<float>(o.z())),
                           ours.options().max_range_m);
  }
  const VoxelAgreement ag = compare_voxels(ours.tree(), plain);
  std::cout << "office tour: occupied agreement " << ag.occupied_jaccard << ", free agreement "
            << ag.free_jaccard << "\n";
  EXPECT_GT(ag.occupied_a, 1000u);
  EXPECT_GE(ag.occupied_jaccard, 0.98);
  EXPECT_GE(ag.free_jaccard, 0.95);

  // Desk tops seen on the tour show in the slice; the slice matches a recomputation.
  HeightSlice full(grid, ours.resolution_m());
  full.recompute(ours.tree());
  int occupied_cells = 0;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const geometry::Cell c = grid.cell_at(i);
    ASSERT_EQ(slice.state(c), full.state(c));
    occupied_cells += slice.occupied(c);
  }
  EXPECT_GT(occupied_cells, 50);
}

}  // namespace
}  // namespace coseek::mapping
