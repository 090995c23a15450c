// `coseek bench mapping`, the occupancy grid and frontier section. Scans are cast with the exact
// grid traversal against the scene's obstacle raster at the laser height (no renderer).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <vector>

#include "bench_mapping.hpp"
#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/core/stopwatch.hpp"
#include "coseek/mapping/frontiers.hpp"
#include "coseek/mapping/occupancy_grid.hpp"
#include "coseek/mapping/raster_scan.hpp"
#include "coseek/sim/primitives.hpp"

namespace coseek::app {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double elapsed_ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// A robot walk through free space: 0.15 m steps, turning at random when blocked.
std::vector<geometry::Pose2> walk(const geometry::Grid2& grid,
                                  const std::vector<std::uint8_t>& inflated,
                                  const sim::Scene& scene, int count) {
  coseek::Rng rng(coseek::derive_seed(0, "bench-grid-walk"));
  auto free_at = [&](const Eigen::Vector2d& p) {
    const geometry::Cell c = grid.cell_of(p);
    return grid.contains(c) && !inflated[grid.index(c)];
  };
  geometry::Pose2 pose = scene.robot_start;
  if (!free_at(pose.position())) {
    for (std::size_t i = 0; i < inflated.size(); ++i) {
      if (!inflated[i]) {
        const Eigen::Vector2d p = grid.center_of(grid.cell_at(i));
        pose = {p.x(), p.y(), 0.0};
        break;
      }
    }
  }
  std::vector<geometry::Pose2> poses;
  while (static_cast<int>(poses.size()) < count) {
    poses.push_back(pose);
    for (int attempt = 0; attempt < 50; ++attempt) {
      const Eigen::Vector2d next =
          pose.position() + 0.15 * Eigen::Vector2d(std::cos(pose.yaw), std::sin(pose.yaw));
      if (free_at(next)) {
        pose.x = next.x();
        pose.y = next.y();
        break;
      }
      pose.yaw = geometry::wrap_angle(pose.yaw + 0.5 + 2.0 * coseek::uniform01(rng));
    }
    pose.yaw = geometry::wrap_angle(pose.yaw + 0.2 * (coseek::uniform01(rng) - 0.5));
  }
  return poses;
}

}  // namespace

nlohmann::json bench_grid_section(const sim::Scene& scene, int repetitions) {
  if (repetitions < 1) throw Error("bench mapping: repetitions must be at least 1");
  const sim::ScenePrimitives prims = sim::build_primitives(scene, {});
  // A 2000 x 2000 grid (100 m at 0.05 m) holding the scene near its centre.
  constexpr double kRes = 0.05;
  constexpr int kSize = 2000;
  const Eigen::Vector2d mid = 0.5 * (scene.min_corner() + scene.max_corner());
  geometry::Grid2 big;
  big.resolution = kRes;
  big.origin_x = std::floor((mid.x() - 0.5 * kSize * kRes) / kRes) * kRes;
  big.origin_y = std::floor((mid.y() - 0.5 * kSize * kRes) / kRes) * kRes;
  big.width = kSize;
  big.height = kSize;
  // Obstacles at the laser height (z band 0.25-0.35 m), and inflated for the walk.
  const std::vector<std::uint8_t> blocked = sim::rasterize_obstacles(prims, big, 0.25, 0.35, 0.0);
  const std::vector<std::uint8_t> inflated = sim::rasterize_obstacles(prims, big, 0.25, 0.35, 0.3);
  mapping::RasterScanOptions so;  // 1081 beams, 270 degrees, 20 m
  const int warmup = 5;
  const std::vector<geometry::Pose2> poses = walk(big, inflated, scene, warmup + repetitions);
  std::vector<mapping::LaserScan> scans;
  scans.reserve(poses.size());
  for (const geometry::Pose2& p : poses) scans.push_back(mapping::cast_scan(big, blocked, p, so));

  mapping::OccupancyGridOptions go;
  go.grow_on_demand = false;
  mapping::OccupancyGrid grid(big, go);
  mapping::FrontierMap incremental, full;
  std::vector<double> scan_ms, scan_cpu_ms, visits, skips, inc_ms, full_ms;
  for (std::size_t k = 0; k < scans.size(); ++k) {
    const double c0 = thread_cpu_ms();
    auto t0 = std::chrono::steady_clock::now();
    const mapping::ScanUpdate update = grid.integrate(scans[k]);
    const double integrate = elapsed_ms(t0);
    const double integrate_cpu = thread_cpu_ms() - c0;
    t0 = std::chrono::steady_clock::now();
    incremental.update(grid);
    const double inc = elapsed_ms(t0);
    t0 = std::chrono::steady_clock::now();
    full.recompute(grid);
    const double fl = elapsed_ms(t0);
    if (static_cast<int>(k) < warmup) continue;
    scan_ms.push_back(integrate);
    scan_cpu_ms.push_back(integrate_cpu);
    visits.push_back(static_cast<double>(update.cells_visited));
    skips.push_back(static_cast<double>(update.blocks_skipped));
    inc_ms.push_back(inc);
    full_ms.push_back(fl);
  }
  // Steady state: a second grid along a longer stretch of the same walk, scans back to back (no
  // frontier work between them, so caches stay warm), median thread CPU time of the last 100.
  std::vector<double> steady_cpu_ms;
  {
    constexpr int kSteadyScans = 200, kSteadyTimed = 100;
    const std::vector<geometry::Pose2> steady_poses = walk(big, inflated, scene, kSteadyScans);
    mapping::OccupancyGrid steady(big, go);
    for (int k = 0; k < kSteadyScans; ++k) {
      const mapping::LaserScan scan = mapping::cast_scan(big, blocked, steady_poses[k], so);
      const double c0 = thread_cpu_ms();
      (void)steady.integrate(scan);
      const double cpu = thread_cpu_ms() - c0;
      if (k >= kSteadyScans - kSteadyTimed) steady_cpu_ms.push_back(cpu);
    }
  }
  if (incremental.frontiers().size() != full.frontiers().size()) {
    throw std::runtime_error("bench mapping: incremental and full frontiers differ");
  }
  // laser_scan_cpu_ms: thread CPU time; laser_cells_visited: cells of the beams' runs computed in
  // blocks with work per scan; laser_blocks_skipped: 8 x 8 block crossings with nothing listed
  // per scan;
  // laser_scan_steady_cpu_ms: the steady state above.
  return {{"laser_scan_ms", median(scan_ms)},
          {"laser_scan_cpu_ms", median(scan_cpu_ms)},
          {"laser_scan_steady_cpu_ms", median(steady_cpu_ms)},
          {"laser_cells_visited", median(visits)},
          {"laser_blocks_skipped", median(skips)},
          {"frontier_update", {{"incremental_ms", median(inc_ms)}, {"full_ms", median(full_ms)}}}};
}

}  // namespace coseek::app
