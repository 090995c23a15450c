// The desk detector behind the real pipeline: frames rendered along the office tour, depth to
// cloud, the PCL filters, the voxel map, the height slice, the tracker; compared with the scene's
// ground truth.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "coseek/datasets/scene_truth.hpp"
#include "coseek/geometry/pointing.hpp"
#include "coseek/mapping/height_slice.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/perception/depth_to_cloud.hpp"
#include "coseek/perception/desk_detector.hpp"
#include "coseek/perception/filter_pipeline.hpp"
#include "coseek/sim/recorder.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensors.hpp"
#include "coseek/sim/tour.hpp"

namespace coseek::perception {
namespace {

using Polygon = std::vector<Eigen::Vector2d>;

// Intersection over union, sampled every 1 cm.
double iou(const Polygon& a, const Polygon& b) {
  Eigen::Vector2d lo = a.front(), hi = a.front();
  for (const Polygon* p : {&a, &b}) {
    for (const auto& v : *p) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
  }
  int both = 0, either = 0;
  for (double x = lo.x() + 0.005; x < hi.x(); x += 0.01) {
    for (double y = lo.y() + 0.005; y < hi.y(); y += 0.01) {
      const bool ia = geometry::point_in_polygon(a, {x, y}),
                 ib = geometry::point_in_polygon(b, {x, y});
      both += ia && ib;
      either += ia || ib;
    }
  }
  return either > 0 ? static_cast<double>(both) / either : 0.0;
}

TEST(DeskPipeline, OfficeTourFramesFindTheSeenDesksAndNoFurniture) {
  const sim::Scene scene = sim::load_scene(sim::resolve_scene("office"));
  const auto targets = sim::place_targets(scene, 3);
  const datasets::SceneTruth truth = sim::make_scene_truth(scene, targets);
  const sim::TourOptions tour_options;
  const sim::TourPlan plan = sim::plan_tour(scene, tour_options);
  ASSERT_FALSE(plan.trajectory.empty());
  sim::CameraOptions camera;
  const sim::Renderer renderer(sim::build_primitives(scene, targets), camera);
  coseek::Rng rng(coseek::derive_seed(3, "desk-pipeline-test"));

  mapping::VoxelMap map;
  const geometry::Grid2 grid =
      geometry::Grid2::covering(scene.min_corner(), scene.max_corner(), 0.05);
  mapping::HeightSlice slice(grid, map.resolution_m());
  DeskTracker tracker;
  // Frames spread over the first part of the tour (the west blocks and more).
  const int frames = 40;
  const double span_s = 0.6 * plan.trajectory.duration_s();
  std::vector<std::vector<int>> ids_over_time;
  for (int i = 0; i < frames; ++i) {
    const double t = plan.trajectory.start_s() + span_s * (i + 0.5) / frames;
    const sim::TrajectorySample s = plan.trajectory.at(t);
    const Eigen::Isometry3d pose =
        sim::camera_pose(s.base, s.pan_rad, s.tilt_rad, tour_options.head);
    const RgbdFrame frame = renderer.render_rgbd(pose, t, rng);
    const Cloud world = filter_cloud(depth_to_camera_cloud(frame), pose);
    map.integrate(world.points, pose.translation());
    slice.update(map.last_changes());
    tracker.update(slice, map);
  }
  const std::vector<Desk>& desks = tracker.desks();
  // The incremental result equals a recomputation from the final map.
  // (Ids differ: a fresh detection numbers the regions in cell order.)
  std::vector<Desk> full = detect_desks(slice, map.tree());
  std::vector<Desk> tracked = desks;
  auto by_place = [](const Desk& a, const Desk& b) {
    return std::make_pair(a.polygon.front().x(), a.polygon.front().y()) <
           std::make_pair(b.polygon.front().x(), b.polygon.front().y());
  };
  std::sort(full.begin(), full.end(), by_place);
  std::sort(tracked.begin(), tracked.end(), by_place);
  ASSERT_EQ(full.size(), tracked.size());
  for (std::size_t i = 0; i < full.size(); ++i) {
    tracked[i].id = full[i].id;
    EXPECT_EQ(full[i], tracked[i]);
  }

  // Desks seen: at least half of the top's cells in the slice.
  int seen = 0;
  for (const datasets::DeskTruth& d : truth.desks) {
    int cells = 0, occupied = 0;
    for (std::size_t i = 0; i < grid.size(); ++i) {
      const geometry::Cell c = grid.cell_at(i);
      if (!geometry::point_in_polygon(d.polygon, grid.center_of(c))) continue;
      ++cells;
      occupied += slice.occupied(c);
    }
    if (occupied < 0.5 * cells) continue;
    ++seen;
    double best = 0.0;
    const Desk* match = nullptr;
    for (const Desk& det : desks) {
      const double v = iou(det.polygon, d.polygon);
      if (v > best) {
        best = v;
        match = &det;
      }
    }
    EXPECT_GE(best, 0.5) << "truth desk " << d.id << " (" << occupied << "/" << cells
                         << " cells seen)";
    if (match != nullptr && best >= 0.5) {
      EXPECT_NEAR(match->top_height_m, d.top_height_m, 0.05) << "desk " << d.id;
    }
  }
  EXPECT_GE(seen, 6) << "the frames should show several desks";
  // Every detection is a desk: no shelf, cabinet, partition or chair.
  for (const Desk& det : desks) {
    double best = 0.0;
    for (const datasets::DeskTruth& d : truth.desks)
      best = std::max(best, iou(det.polygon, d.polygon));
    EXPECT_GE(best, 0.5) << "detection " << det.id << " matches no desk";
    for (const datasets::ObstacleTruth& o : truth.obstacles) {
      if (o.kind == "chair") continue;
      EXPECT_LT(iou(det.polygon, o.footprint), 0.1) << "detection " << det.id << " on " << o.name;
    }
  }
  EXPECT_GE(desks.size(), 6u);
}

}  // namespace
}  // namespace coseek::perception
