#pragma once
// The robot's pan/tilt head and the camera on it: where the camera's optical frame is for a base
// pose and head angles (the simulator renders from it; the robot plans its views with it).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coseek/geometry/pose.hpp"

namespace coseek::robot {

// The pan/tilt head carrying the camera, mounted on the robot base.
struct HeadOptions {
  double mount_height_m = 1.0;  // height of the camera's optical centre above the floor
  double forward_offset_m = 0.0;
  double min_tilt_rad = -1.2;  // negative tilt looks down
  double max_tilt_rad = 0.5;
  double max_pan_rad = 3.0;
};

// The camera's optical frame in the world for a robot at `base` with head pan (about +z, left
// positive) and tilt (positive up).
[[nodiscard]] Eigen::Isometry3d camera_pose(const geometry::Pose2& base, double pan_rad,
                                            double tilt_rad, const HeadOptions& head = {});

// Head angles that point the camera at `target` from a robot at `base` (tilt negative = down).
void aim_head(const geometry::Pose2& base, const Eigen::Vector3d& target, const HeadOptions& head,
              double& pan_rad, double& tilt_rad);

}  // namespace coseek::robot
