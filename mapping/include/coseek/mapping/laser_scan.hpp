#pragma once
// A planar laser scan with the sensor's pose in the world.

#include <cmath>
#include <limits>
#include <vector>

#include "coseek/geometry/pose.hpp"

namespace coseek::mapping {

struct LaserScan {
  double timestamp_s = 0.0;
  geometry::Pose2 world_T_laser;  // the sensor's pose in the plane
  double height_m = 0.3;          // height of the scan plane above the floor
  double angle_min_rad = 0.0;     // bearing of beam 0 in the sensor frame
  double angle_increment_rad = 0.0;
  double range_min_m = 0.05;
  double range_max_m = 20.0;
  // Per beam: a return in [range_min_m, range_max_m]; +infinity = no return within range_max_m
  // (the beam still proves free space up to range_max_m); NaN = invalid reading (ignored).
  std::vector<float> ranges_m;

  [[nodiscard]] static constexpr float no_return() {
    return std::numeric_limits<float>::infinity();
  }
  [[nodiscard]] double bearing(std::size_t i) const {
    return angle_min_rad + static_cast<double>(i) * angle_increment_rad;
  }
  [[nodiscard]] bool is_return(std::size_t i) const {
    const float r = ranges_m[i];
    return std::isfinite(r) && r >= range_min_m && r <= range_max_m;
  }
};

}  // namespace coseek::mapping
