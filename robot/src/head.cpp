#include "coseek/robot/head.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "coseek/geometry/angles.hpp"

namespace coseek::robot {

Eigen::Isometry3d camera_pose(const geometry::Pose2& base, double pan_rad, double tilt_rad,
                              const HeadOptions& head) {
  // The head cannot turn beyond its limits: clamp like the real pan/tilt unit.
  const double pan = std::clamp(pan_rad, -head.max_pan_rad, head.max_pan_rad);
  const double tilt = std::clamp(tilt_rad, head.min_tilt_rad, head.max_tilt_rad);
  // Head frame: x forward, y left, z up; pan about +z, then tilt (positive raises x towards +z).
  const Eigen::Matrix3d world_R_head =
      (Eigen::AngleAxisd(base.yaw + pan, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(-tilt, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  // Optical axes in the head frame: z = forward, x = right (-y), y = down (-z).
  Eigen::Matrix3d head_R_optical;
  head_R_optical.col(0) = -Eigen::Vector3d::UnitY();
  head_R_optical.col(1) = -Eigen::Vector3d::UnitZ();
  head_R_optical.col(2) = Eigen::Vector3d::UnitX();
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
  world_T_camera.linear() = world_R_head * head_R_optical;
  const Eigen::Vector2d mount = base.transform({head.forward_offset_m, 0.0});
  world_T_camera.translation() = Eigen::Vector3d(mount.x(), mount.y(), head.mount_height_m);
  return world_T_camera;
}

void aim_head(const geometry::Pose2& base, const Eigen::Vector3d& target, const HeadOptions& head,
              double& pan_rad, double& tilt_rad) {
  const Eigen::Vector2d mount = base.transform({head.forward_offset_m, 0.0});
  const Eigen::Vector3d d = target - Eigen::Vector3d(mount.x(), mount.y(), head.mount_height_m);
  pan_rad = geometry::wrap_angle(std::atan2(d.y(), d.x()) - base.yaw);
  tilt_rad = std::atan2(d.z(), std::hypot(d.x(), d.y()));
}

}  // namespace coseek::robot
