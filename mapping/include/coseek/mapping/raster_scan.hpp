#pragma once
// Laser scans cast against an obstacle raster (1 = blocked), with the exact grid traversal.
// Used where no renderer is wanted: benchmarks, tests, quick experiments.

#include <cstdint>
#include <vector>

#include "coseek/geometry/grid2.hpp"
#include "coseek/geometry/pose.hpp"
#include "coseek/mapping/laser_scan.hpp"

namespace coseek::mapping {

struct RasterScanOptions {
  int beams = 1081;
  double fov_rad = 4.71238898038469;  // 270 degrees, centred on the heading
  double range_min_m = 0.05;
  double range_max_m = 20.0;
  double height_m = 0.3;
};

// Each beam returns the distance to where it enters the first blocked cell (plus 1 mm, so the
// end point lies inside that cell), or +inf when nothing is blocked within range_max_m. Cells
// outside the raster are not blocked.
[[nodiscard]] LaserScan cast_scan(const geometry::Grid2& grid,
                                  const std::vector<std::uint8_t>& blocked,
                                  const geometry::Pose2& world_T_laser,
                                  const RasterScanOptions& options = {});

}  // namespace coseek::mapping
