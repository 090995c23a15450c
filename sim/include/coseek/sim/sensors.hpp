#pragma once
// Simulated sensors: an RGB-D camera on a pan/tilt head and a planar laser, ray cast against the
// scene's primitives (Embree). Embree types stay in the .cpp.

#include <cstdint>
#include <memory>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coseek/core/random.hpp"
#include "coseek/geometry/pose.hpp"
#include "coseek/mapping/laser_scan.hpp"
#include "coseek/perception/rgbd_frame.hpp"
#include "coseek/robot/head.hpp"
#include "coseek/sim/primitives.hpp"

namespace coseek::sim {

// The robot's head carries the simulated camera.
using robot::camera_pose;
using robot::HeadOptions;

struct CameraOptions {
  perception::CameraIntrinsics intrinsics = perception::CameraIntrinsics::xtion();
  // Kinect axial noise sigma(z) = a + b (z - c)^2 (metres); off when depth_noise is false.
  bool depth_noise = true;
  double noise_a_m = 0.0012;
  double noise_b_per_m = 0.0019;
  double noise_c_m = 0.4;
};

struct LaserOptions {
  double height_m = 0.3;
  double fov_deg = 270.0;
  double step_deg = 0.25;  // 270 / 0.25 + 1 = 1081 beams
  double range_min_m = 0.05;
  double range_max_m = 20.0;
  bool noise = true;
  double sigma_m = 0.01;
};

class Renderer {
 public:
  // Builds the acceleration structure over `primitives` (static scene geometry).
  Renderer(const ScenePrimitives& primitives, CameraOptions camera = {}, LaserOptions laser = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  // Places the moving person (or removes it with std::nullopt).
  void set_person(const std::optional<Eigen::Vector2d>& position, const PersonShape& shape = {});

  // Renders depth (z along the optical axis, 0 outside [min, max]), colour with simple shading,
  // and the ground-truth label image. Noise (when enabled) is drawn from `rng`.
  [[nodiscard]] perception::RgbdFrame render_rgbd(const Eigen::Isometry3d& world_T_camera,
                                                  double timestamp_s, coseek::Rng& rng) const;
  // The same into `frame`, reusing its buffers (no allocation once it has the right size: a
  // simulation loop rendering every tick should keep one frame and call this).
  void render_rgbd(const Eigen::Isometry3d& world_T_camera, double timestamp_s, coseek::Rng& rng,
                   perception::RgbdFrame& frame) const;
  // One planar scan from a laser at `world_T_laser` (height from LaserOptions).
  [[nodiscard]] mapping::LaserScan scan(const geometry::Pose2& world_T_laser, double timestamp_s,
                                        coseek::Rng& rng) const;

  [[nodiscard]] const CameraOptions& camera_options() const;
  [[nodiscard]] const LaserOptions& laser_options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coseek::sim
