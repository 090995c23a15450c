#include <algorithm>
#include <deque>

#include "coseek/core/random.hpp"
#include "coseek/geometry/grid2.hpp"
#include "coseek/sim/sensor_poses.hpp"

namespace coseek::sim {

std::vector<SensorPose> sample_sensor_poses(const Scene& scene, const ScenePrimitives& primitives,
                                            int count, std::uint64_t seed,
                                            const SensorPoseOptions& options) {
  std::vector<SensorPose> poses;
  if (count <= 0) return poses;
  poses.push_back(SensorPose{scene.robot_start, 0.0, -0.3});
  if (count == 1) return poses;

  const geometry::Grid2 grid =
      geometry::Grid2::covering(scene.min_corner(), scene.max_corner(), options.resolution_m);
  // Obstacles between the floor and the top of a robot (everything a base could collide with).
  const std::vector<std::uint8_t> blocked =
      rasterize_obstacles(primitives, grid, 0.01, 2.0, options.clearance_m);
  // Free cells reachable from the start (4-connected flood fill); all free cells if the start
  // itself is blocked.
  std::vector<std::uint8_t> reach(grid.size(), 0);
  const auto start = grid.cell_in_grid(scene.robot_start.position());
  if (start && !blocked[grid.index(*start)]) {
    std::deque<geometry::Cell> queue{*start};
    reach[grid.index(*start)] = 1;
    while (!queue.empty()) {
      const geometry::Cell c = queue.front();
      queue.pop_front();
      const geometry::Cell next[4] = {
          {c.x + 1, c.y}, {c.x - 1, c.y}, {c.x, c.y + 1}, {c.x, c.y - 1}};
      for (const geometry::Cell& n : next) {
        if (!grid.contains(n)) continue;
        const std::size_t i = grid.index(n);
        if (blocked[i] || reach[i]) continue;
        reach[i] = 1;
        queue.push_back(n);
      }
    }
  } else {
    for (std::size_t i = 0; i < grid.size(); ++i) reach[i] = !blocked[i];
  }
  std::vector<std::size_t> free_cells;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (reach[i]) free_cells.push_back(i);
  }
  if (free_cells.empty()) return poses;

  coseek::Rng rng(coseek::derive_seed(seed, "sensor-poses"));
  while (static_cast<int>(poses.size()) < count) {
    const auto pick = std::min(
        free_cells.size() - 1,
        static_cast<std::size_t>(coseek::uniform01(rng) * static_cast<double>(free_cells.size())));
    const Eigen::Vector2d p = grid.center_of(grid.cell_at(free_cells[pick]));
    SensorPose s;
    s.base = geometry::Pose2{p.x(), p.y(),
                             geometry::wrap_angle(2.0 * geometry::kPi * coseek::uniform01(rng))};
    s.pan_rad = options.max_abs_pan_rad * (2.0 * coseek::uniform01(rng) - 1.0);
    s.tilt_rad = options.min_tilt_rad +
                 (options.max_tilt_rad - options.min_tilt_rad) * coseek::uniform01(rng);
    poses.push_back(s);
  }
  return poses;
}

}  // namespace coseek::sim
