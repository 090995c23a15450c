#pragma once
// Planar poses and angle helpers. Angles in radians unless the name says otherwise.

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace coseek::geometry {

inline constexpr double kPi = 3.14159265358979323846;

[[nodiscard]] inline double deg_to_rad(double deg) { return deg * kPi / 180.0; }
[[nodiscard]] inline double rad_to_deg(double rad) { return rad * 180.0 / kPi; }

// Wraps an angle to (-pi, pi].
[[nodiscard]] inline double wrap_angle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;
}

// A pose in the plane: position (m) and heading yaw (rad, counter-clockwise from +x).
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;

  [[nodiscard]] Eigen::Vector2d position() const { return {x, y}; }
  // Maps a point given in this pose's frame into the parent frame.
  [[nodiscard]] Eigen::Vector2d transform(const Eigen::Vector2d& p) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    return {x + c * p.x() - s * p.y(), y + s * p.x() + c * p.y()};
  }
  // The 3D isometry of this pose lifted to height z (rotation about +z).
  [[nodiscard]] Eigen::Isometry3d to_isometry3(double z = 0.0) const {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.translation() = Eigen::Vector3d(x, y, z);
    t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return t;
  }
};

}  // namespace coseek::geometry
