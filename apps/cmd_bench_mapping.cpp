// coseek bench mapping: frame integration into the voxel map against OcTree::insertPointCloud
// (plain and discretize) on rendered 640x480 frames of an office tour, the height slice update,
// and the occupancy grid section (apps/bench_mapping_grid.cpp). Prints JSON; times are medians.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <ctime>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench_mapping.hpp"
#include "cli.hpp"
#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/core/stopwatch.hpp"
#include "coseek/mapping/height_slice.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/perception/depth_to_cloud.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensors.hpp"
#if __has_include("coseek/sim/tour.hpp")
#include "coseek/sim/tour.hpp"
#define COSEEK_BENCH_MAPPING_TOUR 1
#endif

namespace {

namespace sim = coseek::sim;
namespace mapping = coseek::mapping;
namespace perception = coseek::perception;
namespace geometry = coseek::geometry;
using coseek::thread_cpu_ms;

struct Frame {
  std::vector<Eigen::Vector3f> points;
  Eigen::Vector3d origin;
};

double now_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Camera poses along the office tour: `count` instants spread evenly over the trajectory.
std::vector<Eigen::Isometry3d> tour_poses(const sim::Scene& scene, int count) {
  std::vector<Eigen::Isometry3d> poses;
#ifdef COSEEK_BENCH_MAPPING_TOUR
  const sim::TourOptions options;
  const sim::TourPlan plan = sim::plan_tour(scene, options);
  if (plan.trajectory.empty()) throw coseek::Error("bench mapping: the tour of the scene is empty");
  for (int i = 0; i < count; ++i) {
    const double t = plan.trajectory.start_s() +
                     plan.trajectory.duration_s() * (i + 0.5) / static_cast<double>(count);
    const sim::TrajectorySample s = plan.trajectory.at(t);
    poses.push_back(sim::camera_pose(s.base, s.pan_rad, s.tilt_rad, options.head));
  }
#else
  // A deterministic stand-in: views of the desks in turn from 1.2 m, head aimed at the top.
  if (scene.desks.empty()) throw coseek::Error("bench mapping: the scene has no desks");
  const sim::HeadOptions head;
  for (int i = 0; i < count; ++i) {
    const sim::Desk& desk = scene.desks[static_cast<std::size_t>(i) % scene.desks.size()];
    const double around = desk.yaw_rad - 0.5 * geometry::kPi + 0.4 * (i / scene.desks.size());
    const Eigen::Vector2d base =
        desk.center -
        (0.5 * desk.size_m.y() + 1.2) * Eigen::Vector2d(std::cos(around), std::sin(around));
    const Eigen::Vector2d to_desk = desk.center - base;
    const geometry::Pose2 pose{base.x(), base.y(), std::atan2(to_desk.y(), to_desk.x())};
    const double tilt = std::atan2(desk.top_height_m - head.mount_height_m, to_desk.norm());
    poses.push_back(sim::camera_pose(pose, 0.0, tilt, head));
  }
#endif
  return poses;
}

std::vector<Frame> render_frames(const sim::Scene& scene, int count) {
  const sim::Renderer renderer(sim::build_primitives(scene, sim::place_targets(scene, 1)));
  coseek::Rng rng(coseek::derive_seed(1, "bench-mapping-depth"));
  std::vector<Frame> frames;
  double t = 0.0;
  for (const Eigen::Isometry3d& pose : tour_poses(scene, count)) {
    const perception::RgbdFrame rgbd = renderer.render_rgbd(pose, t, rng);
    frames.push_back({perception::depth_to_world_cloud(rgbd).points, pose.translation()});
    t += 1.0;
  }
  return frames;
}

octomap::Pointcloud to_octomap(const std::vector<Eigen::Vector3f>& points) {
  octomap::Pointcloud pc;
  pc.reserve(points.size());
  for (const Eigen::Vector3f& p : points) pc.push_back(p.x(), p.y(), p.z());
  return pc;
}

octomap::point3d to_point3d(const Eigen::Vector3d& p) {
  return {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
}

nlohmann::json bench_voxel_section(const sim::Scene& scene, int frame_count, int repetitions) {
  coseek::app::info("bench mapping: rendering " + std::to_string(frame_count) + " frames of the " +
                    scene.name + " tour");
  const std::vector<Frame> frames = render_frames(scene, frame_count);
  const mapping::VoxelMapOptions options;

  // One frame into an empty map each repetition: the tour's frame with the most distinct
  // endpoint voxels (the most work for our integration; a close-up of a desk has few).
  mapping::VoxelMap timed(options);  // long-lived, as in the pipeline: cleared between runs
  std::size_t frame_index = 0, most_rays = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    timed.clear();
    const std::size_t rays = timed.integrate(frames[i].points, frames[i].origin).rays_cast;
    if (rays > most_rays) {
      most_rays = rays;
      frame_index = i;
    }
  }
  const Frame& frame = frames[frame_index];
  const octomap::Pointcloud frame_pc = to_octomap(frame.points);
  std::vector<double> ours, plain, discretize, ours_cpu, plain_cpu, discretize_cpu;
  for (int r = 0; r < repetitions; ++r) {
    {
      timed.clear();
      const double c0 = thread_cpu_ms(), t0 = now_ms();
      const mapping::IntegrationStats st = timed.integrate(frame.points, frame.origin);
      ours.push_back(now_ms() - t0);
      ours_cpu.push_back(thread_cpu_ms() - c0);
      if (r == 0) {
        coseek::app::detail("frame: " + std::to_string(st.points_in) + " points, " +
                            std::to_string(st.beyond_max_range) + " beyond max range, " +
                            std::to_string(st.rays_cast) + " rays, " +
                            std::to_string(st.free_updates) + " free and " +
                            std::to_string(st.occupied_updates) + " occupied updates");
      }
    }
    for (const bool discrete : {false, true}) {
      octomap::OcTree tree(options.resolution_m);
      const double c0 = thread_cpu_ms(), t0 = now_ms();
      tree.insertPointCloud(frame_pc, to_point3d(frame.origin), options.max_range_m, false,
                            discrete);
      (discrete ? discretize : plain).push_back(now_ms() - t0);
      (discrete ? discretize_cpu : plain_cpu).push_back(thread_cpu_ms() - c0);
    }
  }

  // The whole sequence through both, for the agreement; the slice follows our map.
  coseek::app::info("bench mapping: integrating the sequence (ours and plain insertPointCloud)");
  mapping::VoxelMap map(options);
  octomap::OcTree reference(options.resolution_m);
  const geometry::Grid2 grid =
      geometry::Grid2::covering(scene.min_corner(), scene.max_corner(), options.resolution_m);
  mapping::HeightSlice slice(grid, options.resolution_m);
  std::vector<double> slice_ms;
  std::size_t occupied_cells = 0;
  for (const Frame& f : frames) {
    (void)map.integrate(f.points, f.origin);
    const double t0 = now_ms();
    slice.update(map.last_changes());
    slice_ms.push_back(now_ms() - t0);
    reference.insertPointCloud(to_octomap(f.points), to_point3d(f.origin), options.max_range_m);
  }
  for (std::size_t i = 0; i < grid.size(); ++i) occupied_cells += slice.occupied(grid.cell_at(i));
  const mapping::VoxelAgreement agreement = mapping::compare_voxels(map.tree(), reference);

  const double ours_ms = median(ours), plain_ms = median(plain);
  nlohmann::json out;
  out["frame_integration"] = {
      {"ours_ms", ours_ms},
      {"plain_ms", plain_ms},
      {"discretize_ms", median(discretize)},
      {"speedup_vs_plain", ours_ms > 0.0 ? plain_ms / ours_ms : 0.0},
      {"occupied_agreement", agreement.occupied_jaccard},
      {"free_agreement", agreement.free_jaccard},
      {"ours_cpu_ms", median(ours_cpu)},
      {"plain_cpu_ms", median(plain_cpu)},
      {"discretize_cpu_ms", median(discretize_cpu)},
      {"frame_points", frame.points.size()},
      {"frame_index", frame_index},
      {"frames", frames.size()},
      {"occupied_voxels", agreement.occupied_a},
      {"free_voxels", agreement.free_a},
  };
  out["slice_update_ms"] = median(slice_ms);
  out["slice_occupied_cells"] = occupied_cells;
  return out;
}

const coseek::app::CommandRegistration kBenchMapping{
    "bench mapping",
    "Benchmark mapping: voxel frame integration vs OctoMap insertPointCloud, height slice, "
    "occupancy grid and frontiers (JSON, median times)",
    [](CLI::App& sub) -> coseek::app::RunFn {
      struct Args {
        std::string scene = "office";
        int frames = 20;
        int repetitions = 5;
      };
      auto a = std::make_shared<Args>();
      sub.add_option("--scene", a->scene, "shipped scene name or scene file (default office)");
      sub.add_option("--frames", a->frames, "frames of the tour (default 20)")
          ->check(CLI::Range(1, 1000));
      sub.add_option("--repetitions", a->repetitions, "timed repetitions (default 5)")
          ->check(CLI::Range(1, 1000));
      return [a] {
        const sim::Scene scene = sim::load_scene(sim::resolve_scene(a->scene));
        nlohmann::json out = bench_voxel_section(scene, a->frames, a->repetitions);
        const nlohmann::json grid = coseek::app::bench_grid_section(scene, a->repetitions);
        for (auto it = grid.begin(); it != grid.end(); ++it) out[it.key()] = it.value();
        std::cout << out.dump(2) << "\n";
        return 0;
      };
    }};

}  // namespace
