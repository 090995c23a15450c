#pragma once
// An RGB-D frame as a camera delivers it (simulated or recorded). Eigen only: no PCL/OpenCV here.
// Camera optical frame: z forward, x right, y down (as ROS and the TUM RGB-D benchmark use).

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace coseek::perception {

// Pinhole intrinsics. Pixel (u, v) (column, row; centre of the top-left pixel is (0, 0)) sees the
// ray through ((u - cx) / fx, (v - cy) / fy, 1) in the optical frame.
struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  double min_depth_m = 0.5;   // readings outside [min, max] are invalid (0 in the depth image)
  double max_depth_m = 3.5;

  // Intrinsics with the given full fields of view (degrees), principal point at the centre.
  [[nodiscard]] static CameraIntrinsics from_fov(int width, int height, double hfov_deg,
                                                 double vfov_deg) {
    CameraIntrinsics k;
    k.width = width;
    k.height = height;
    k.cx = 0.5 * (width - 1);
    k.cy = 0.5 * (height - 1);
    k.fx = 0.5 * width / std::tan(0.5 * hfov_deg * 3.14159265358979323846 / 180.0);
    k.fy = 0.5 * height / std::tan(0.5 * vfov_deg * 3.14159265358979323846 / 180.0);
    return k;
  }
  // The ASUS Xtion PRO LIVE of the HSR robot: 640x480, 58 x 45 degrees, depth 0.5-3.5 m.
  [[nodiscard]] static CameraIntrinsics xtion() { return from_fov(640, 480, 58.0, 45.0); }

  // Back-projects pixel (u, v) with depth z (along the optical axis) into the optical frame.
  [[nodiscard]] Eigen::Vector3d back_project(double u, double v, double z) const {
    return {(u - cx) / fx * z, (v - cy) / fy * z, z};
  }
  // Projects an optical-frame point; z must be positive.
  [[nodiscard]] Eigen::Vector2d project(const Eigen::Vector3d& p) const {
    return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy};
  }
};

struct RgbdFrame {
  double timestamp_s = 0.0;
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();  // optical frame in world
  std::vector<std::uint8_t> rgb;      // row-major, 3 bytes per pixel (R, G, B)
  std::vector<float> depth_m;         // row-major, z along the optical axis; 0 = no reading
  std::vector<std::uint16_t> labels;  // optional ground truth (sim::Label per pixel), else empty

  [[nodiscard]] std::size_t pixel(int u, int v) const {
    return static_cast<std::size_t>(v) * static_cast<std::size_t>(intrinsics.width) +
           static_cast<std::size_t>(u);
  }
};

}  // namespace coseek::perception
