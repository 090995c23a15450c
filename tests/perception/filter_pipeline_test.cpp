#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <tuple>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/perception/filter_pipeline.hpp"

namespace coseek::perception {
namespace {

// A grid of points on the plane z = depth (sensor frame), spacing `step`.
Cloud plane_cloud(double depth, double half, double step) {
  Cloud c;
  for (double x = -half; x <= half + 1e-9; x += step)
    for (double y = -half; y <= half + 1e-9; y += step)
      c.points.emplace_back(static_cast<float>(x), static_cast<float>(y),
                            static_cast<float>(depth));
  return c;
}

TEST(FilterPipeline, DropsAndCountsNonFiniteAndOutOfRange) {
  Cloud c;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  c.points = {{0, 0, 1.0f}, {nan, 0, 1},  {0, inf, 1},    {0, 0, -inf},
              {0, 0, 0.3f}, {0, 0, 4.0f}, {0.1f, 0, 2.0f}};
  FilterOptions o;
  o.voxel_leaf_m = 0.0;
  FilterStats s;
  const Cloud out = filter_cloud(c, Eigen::Isometry3d::Identity(), o, &s);
  EXPECT_EQ(s.points_in, 7u);
  EXPECT_EQ(s.dropped_nonfinite, 3u);
  EXPECT_EQ(s.dropped_range, 2u);  // 0.3 m and 4.0 m lie outside [0.5, 3.5]
  EXPECT_EQ(s.points_out, 2u);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_FLOAT_EQ(out.points[0].z(), 1.0f);
  EXPECT_FLOAT_EQ(out.points[1].x(), 0.1f);
}

TEST(FilterPipeline, OnlyNonFiniteGivesEmptyCloudNotCrash) {
  Cloud c;
  for (int i = 0; i < 1000; ++i)
    c.points.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f);
  FilterStats s;
  const Cloud out = filter_cloud(c, Eigen::Isometry3d::Identity(), {}, &s);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(s.dropped_nonfinite, 1000u);
}

TEST(FilterPipeline, VoxelGridKeepsOnePointPerOccupiedVoxel) {
  // Random points in a 1 m cube at 2 m depth; the voxel grid must keep exactly one point per
  // occupied leaf (counted by brute force), each at the centroid of that leaf's points.
  coseek::Rng rng(coseek::derive_seed(3, "voxel-test"));
  Cloud c;
  for (int i = 0; i < 20000; ++i) {
    c.points.emplace_back(static_cast<float>(coseek::uniform01(rng) - 0.5),
                          static_cast<float>(coseek::uniform01(rng) - 0.5),
                          static_cast<float>(1.5 + coseek::uniform01(rng)));
  }
  FilterOptions o;
  o.voxel_leaf_m = 0.1;
  FilterStats s;
  const Cloud out = filter_cloud(c, Eigen::Isometry3d::Identity(), o, &s);
  std::set<std::tuple<int, int, int>> leaves;
  for (const auto& p : c.points) {
    leaves.emplace(static_cast<int>(std::floor(p.x() / 0.1f)),
                   static_cast<int>(std::floor(p.y() / 0.1f)),
                   static_cast<int>(std::floor(p.z() / 0.1f)));
  }
  EXPECT_EQ(out.size(), leaves.size());
  EXPECT_EQ(s.merged_voxel, c.size() - leaves.size());
  // Centroids stay inside the cube.
  for (const auto& p : out.points) {
    EXPECT_LE(std::abs(p.x()), 0.5f);
    EXPECT_GE(p.z(), 1.5f);
    EXPECT_LE(p.z(), 2.5f);
  }
}

TEST(FilterPipeline, TransformsToWorld) {
  Cloud c = plane_cloud(2.0, 0.2, 0.1);
  Eigen::Isometry3d world_T_sensor = Eigen::Isometry3d::Identity();
  world_T_sensor.translation() = Eigen::Vector3d(1, 2, 3);
  world_T_sensor.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()).toRotationMatrix();
  FilterOptions o;
  o.voxel_leaf_m = 0.0;
  const Cloud out = filter_cloud(c, world_T_sensor, o);
  ASSERT_EQ(out.size(), c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d expected = world_T_sensor * c.points[i].cast<double>();
    EXPECT_NEAR((out.points[i].cast<double>() - expected).norm(), 0.0, 1e-5);
  }
}

TEST(FilterPipeline, OutlierRemovalDropsIsolatedPoints) {
  Cloud c = plane_cloud(2.0, 0.5, 0.02);
  const std::size_t dense = c.size();
  c.points.emplace_back(0.0f, 0.0f, 3.0f);  // isolated, 1 m behind the plane
  c.points.emplace_back(0.4f, -0.4f, 1.0f);
  FilterOptions o;
  o.voxel_leaf_m = 0.0;
  o.outlier_removal = true;
  FilterStats s;
  const Cloud out = filter_cloud(c, Eigen::Isometry3d::Identity(), o, &s);
  EXPECT_GE(s.dropped_outliers, 2u);
  for (const auto& p : out.points) EXPECT_NEAR(p.z(), 2.0f, 1e-6);
  EXPECT_GE(out.size(), dense * 9 / 10);
}

TEST(FilterPipeline, OptionsFromYamlWithPositionedErrors) {
  const FilterOptions o =
      parse_filter_options("voxel_leaf_m: 0.05\noutlier_removal: true\n", "f.yaml");
  EXPECT_DOUBLE_EQ(o.voxel_leaf_m, 0.05);
  EXPECT_TRUE(o.outlier_removal);
  try {
    (void)parse_filter_options("max_range_m: 3.0\nvoxel_leaf: 0.05\n", "f.yaml");
    FAIL() << "unknown key accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("f.yaml:2:1: unknown key 'voxel_leaf'", 0), 0u)
        << e.what();
  }
  try {
    (void)parse_filter_options("max_range_m: far\n", "f.yaml");
    FAIL() << "wrong type accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("f.yaml:1:14: 'max_range_m' must be a number", 0), 0u)
        << e.what();
  }
  EXPECT_THROW((void)parse_filter_options("min_range_m: 2\nmax_range_m: 1\n", "f.yaml"), Error);
}

}  // namespace
}  // namespace coseek::perception
