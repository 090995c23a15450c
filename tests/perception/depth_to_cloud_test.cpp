#include "coseek/perception/depth_to_cloud.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "coseek/core/error.hpp"

namespace coseek::perception {
namespace {

RgbdFrame flat_frame(int w, int h, float depth) {
  RgbdFrame f;
  f.intrinsics = CameraIntrinsics::from_fov(w, h, 58.0, 45.0);
  f.depth_m.assign(static_cast<std::size_t>(w) * h, depth);
  f.rgb.resize(3 * f.depth_m.size());
  for (std::size_t i = 0; i < f.depth_m.size(); ++i) {
    f.rgb[3 * i] = static_cast<std::uint8_t>(i % 251);
    f.rgb[3 * i + 1] = static_cast<std::uint8_t>(i % 13);
    f.rgb[3 * i + 2] = 7;
  }
  return f;
}

TEST(DepthToCloud, BackProjectsEveryValidPixelThroughThePinholeModel) {
  const RgbdFrame f = flat_frame(8, 6, 2.0f);
  CloudStats stats;
  const Cloud cloud = depth_to_camera_cloud(f, {}, &stats);
  ASSERT_EQ(cloud.size(), 48u);
  ASSERT_TRUE(cloud.has_colors());
  EXPECT_EQ(stats.points_in, 48u);
  EXPECT_EQ(stats.kept(), 48u);
  const CameraIntrinsics& k = f.intrinsics;
  for (int v = 0; v < 6; ++v) {
    for (int u = 0; u < 8; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * 8 + u;
      const Eigen::Vector3f& p = cloud.points[i];
      EXPECT_FLOAT_EQ(p.z(), 2.0f);
      // Re-projects onto its pixel.
      const Eigen::Vector2d px = k.project(p.cast<double>());
      EXPECT_NEAR(px.x(), u, 1e-4);
      EXPECT_NEAR(px.y(), v, 1e-4);
      EXPECT_EQ(cloud.colors[i][0], f.rgb[3 * i]);
      EXPECT_EQ(cloud.colors[i][1], f.rgb[3 * i + 1]);
    }
  }
  // Optical frame: x right, y down.
  EXPECT_LT(cloud.points[0].x(), 0.0f);
  EXPECT_LT(cloud.points[0].y(), 0.0f);
}

TEST(DepthToCloud, DropsInvalidAndOutOfRangeDepthsWithCounts) {
  RgbdFrame f = flat_frame(4, 3, 1.5f);
  f.depth_m[0] = 0.0f;
  f.depth_m[1] = std::numeric_limits<float>::quiet_NaN();
  f.depth_m[2] = std::numeric_limits<float>::infinity();
  f.depth_m[3] = -1.0f;
  f.depth_m[4] = 0.3f;  // below min 0.5
  f.depth_m[5] = 3.6f;  // above max 3.5
  f.depth_m[6] = 3.5f;  // at the limit: kept
  CloudStats stats;
  const Cloud cloud = depth_to_camera_cloud(f, {}, &stats);
  EXPECT_EQ(stats.points_in, 12u);
  EXPECT_EQ(stats.dropped_invalid, 4u);
  EXPECT_EQ(stats.dropped_out_of_range, 2u);
  EXPECT_EQ(cloud.size(), 6u);
  EXPECT_EQ(cloud.colors.size(), 6u);
  EXPECT_FLOAT_EQ(cloud.points[0].z(), 3.5f);
  EXPECT_EQ(cloud.colors[0][0], f.rgb[3 * 6]);

  DepthToCloudOptions narrow;
  narrow.min_depth_m = 0.2;
  narrow.max_depth_m = 1.0;
  const Cloud near = depth_to_camera_cloud(f, narrow, &stats);
  EXPECT_EQ(near.size(), 1u);  // only the 0.3 m pixel
  EXPECT_EQ(stats.dropped_out_of_range, 7u);
}

TEST(DepthToCloud, WorldCloudAppliesTheCameraPose) {
  RgbdFrame f = flat_frame(5, 4, 1.0f);
  f.rgb.clear();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -1.0, 0.3).normalized()).matrix();
  t.translation() = Eigen::Vector3d(1.0, -2.0, 0.5);
  f.world_T_camera = t;
  const Cloud cam = depth_to_camera_cloud(f);
  const Cloud world = depth_to_world_cloud(f);
  ASSERT_EQ(cam.size(), world.size());
  EXPECT_FALSE(world.has_colors());
  for (std::size_t i = 0; i < cam.size(); ++i) {
    const Eigen::Vector3d expected = t * cam.points[i].cast<double>();
    EXPECT_NEAR((world.points[i].cast<double>() - expected).norm(), 0.0, 1e-5);
  }
}

TEST(DepthToCloud, StrideSkipsPixels) {
  const RgbdFrame f = flat_frame(10, 7, 2.0f);
  DepthToCloudOptions o;
  o.stride = 3;
  CloudStats stats;
  const Cloud c = depth_to_camera_cloud(f, o, &stats);
  EXPECT_EQ(stats.points_in, 4u * 3u);  // u = 0,3,6,9; v = 0,3,6
  EXPECT_EQ(c.size(), 12u);
}

TEST(DepthToCloud, MismatchedImageIsAnError) {
  RgbdFrame f = flat_frame(4, 3, 1.0f);
  f.depth_m.pop_back();
  EXPECT_THROW((void)depth_to_camera_cloud(f), Error);
}

}  // namespace
}  // namespace coseek::perception
