#pragma once
// Sensor poses spread over a scene's free floor: for benchmarks and for sampling views.

#include <cstdint>
#include <vector>

#include "coseek/geometry/pose.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"

namespace coseek::sim {

struct SensorPose {
  geometry::Pose2 base;  // robot base in the world (the laser sits here)
  double pan_rad = 0.0;
  double tilt_rad = 0.0;
};

struct SensorPoseOptions {
  double clearance_m = 0.3;    // radius of the disc robot: its centre keeps this far from obstacles
  double resolution_m = 0.05;  // grid on which free, reachable floor is found
  double max_abs_pan_rad = 1.0;  // pan drawn uniformly in [-max, max]
  double min_tilt_rad = -0.7;    // tilt drawn uniformly in [min, max] (looking at desks and aisles)
  double max_tilt_rad = 0.1;
};

// The robot start (pan 0, tilt -0.3) followed by `count - 1` poses drawn from `seed`: positions
// uniform over the free floor reachable from the robot start, heading uniform, pan and tilt as in
// the options. Deterministic for a given scene, count and seed.
[[nodiscard]] std::vector<SensorPose> sample_sensor_poses(const Scene& scene,
                                                          const ScenePrimitives& primitives,
                                                          int count, std::uint64_t seed,
                                                          const SensorPoseOptions& options = {});

}  // namespace coseek::sim
