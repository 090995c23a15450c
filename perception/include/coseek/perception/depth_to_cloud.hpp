#pragma once
// Depth image -> point cloud, in the camera's optical frame or in the world (through
// RgbdFrame::world_T_camera), with per-point colour. Pixels with depth 0, NaN or inf are dropped
// as invalid, depths outside [min, max] as out of range; both are counted.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "coseek/perception/rgbd_frame.hpp"

namespace coseek::perception {

using Rgb8 = std::array<std::uint8_t, 3>;

// A plain point cloud: points and, when the frame had colour, one colour per point.
struct Cloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<Rgb8> colors;  // empty, or the same size as points

  [[nodiscard]] std::size_t size() const { return points.size(); }
  [[nodiscard]] bool empty() const { return points.empty(); }
  [[nodiscard]] bool has_colors() const { return !colors.empty(); }
};

struct CloudStats {
  std::size_t points_in = 0;             // pixels looked at
  std::size_t dropped_invalid = 0;       // depth 0, negative, NaN or inf
  std::size_t dropped_out_of_range = 0;  // depth outside [min_depth_m, max_depth_m]
  [[nodiscard]] std::size_t kept() const {
    return points_in - dropped_invalid - dropped_out_of_range;
  }
};

struct DepthToCloudOptions {
  // Depth limits (m, along the optical axis); unset = the frame's intrinsics min/max_depth_m.
  std::optional<double> min_depth_m;
  std::optional<double> max_depth_m;
  int stride = 1;  // use every stride-th pixel in u and v (1 = all)
};

// Points in the optical frame (z forward, x right, y down). Throws coseek::Error when the depth
// image does not match the intrinsics' size. `stats` (optional) receives the counts.
[[nodiscard]] Cloud depth_to_camera_cloud(const RgbdFrame& frame,
                                          const DepthToCloudOptions& options = {},
                                          CloudStats* stats = nullptr);
// The same points mapped into the world with frame.world_T_camera.
[[nodiscard]] Cloud depth_to_world_cloud(const RgbdFrame& frame,
                                         const DepthToCloudOptions& options = {},
                                         CloudStats* stats = nullptr);

}  // namespace coseek::perception
