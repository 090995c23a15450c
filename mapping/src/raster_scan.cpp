#include "coseek/mapping/raster_scan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "coseek/core/error.hpp"
#include "coseek/mapping/ray_traversal.hpp"

namespace coseek::mapping {

LaserScan cast_scan(const geometry::Grid2& grid, const std::vector<std::uint8_t>& blocked,
                    const geometry::Pose2& world_T_laser, const RasterScanOptions& options) {
  if (blocked.size() != grid.size()) throw Error("cast_scan: raster does not match its grid");
  if (options.beams < 2) throw Error("cast_scan: at least two beams");
  LaserScan scan;
  scan.world_T_laser = world_T_laser;
  scan.height_m = options.height_m;
  scan.range_min_m = options.range_min_m;
  scan.range_max_m = options.range_max_m;
  scan.angle_min_rad = -0.5 * options.fov_rad;
  scan.angle_increment_rad = options.fov_rad / (options.beams - 1);
  scan.ranges_m.resize(static_cast<std::size_t>(options.beams));
  const Eigen::Vector2d o = world_T_laser.position();
  for (int i = 0; i < options.beams; ++i) {
    const double a = world_T_laser.yaw + scan.bearing(static_cast<std::size_t>(i));
    const Eigen::Vector2d d(std::cos(a), std::sin(a));
    float range = LaserScan::no_return();
    traverse_ray(grid, o, o + options.range_max_m * d, [&](const geometry::Cell& c) {
      if (!grid.contains(c) || !blocked[grid.index(c)]) return true;
      // Entry distance into the cell: the largest of the per-axis entry distances.
      double t = 0.0;
      const double x0 = grid.origin_x + c.x * grid.resolution;
      const double y0 = grid.origin_y + c.y * grid.resolution;
      if (d.x() != 0.0) {
        const double ta = (x0 - o.x()) / d.x(), tb = (x0 + grid.resolution - o.x()) / d.x();
        t = std::max(t, std::min(ta, tb));
      }
      if (d.y() != 0.0) {
        const double ta = (y0 - o.y()) / d.y(), tb = (y0 + grid.resolution - o.y()) / d.y();
        t = std::max(t, std::min(ta, tb));
      }
      const double r = t + 1e-3;
      if (r <= options.range_max_m) range = static_cast<float>(std::max(r, options.range_min_m));
      return false;
    });
    scan.ranges_m[static_cast<std::size_t>(i)] = range;
  }
  return scan;
}

}  // namespace coseek::mapping
