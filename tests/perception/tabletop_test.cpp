// Tabletop detection without a pose: synthetic scenes with known geometry, and the two real
// captures (env COSEEK_REAL_DATA, default COSEEK_REAL_DATA_DEFAULT; skipped when absent).
#include "coseek/perception/tabletop.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>

#include <gtest/gtest.h>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/datasets/pcd_sequence.hpp"
#include "coseek/geometry/pointing.hpp"

namespace coseek::perception {
namespace {
namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / kPi;
}

// A synthetic capture: the camera 1.2 m above the floor at the world origin, looking along world
// +x, pitched 25 deg down. World frame: z up. Points are returned in the optical frame.
struct SyntheticScene {
  static constexpr double kCameraHeightM = 1.2;
  static constexpr double kPitchRad = 25.0 * kPi / 180.0;
  // Table top (world): x 1.5..2.5, y -0.6..0.4, z 0.75. Box on it: centre (2.0, -0.1), 0.2 x
  // 0.16, 0.25 high.
  static constexpr double kTableZ = 0.75;
  Eigen::Matrix3d world_R_camera;
  Eigen::Vector3d world_t_camera{0.0, 0.0, kCameraHeightM};
  Cloud cloud;
  coseek::Rng rng{coseek::derive_seed(7, "tabletop-synthetic")};
  std::size_t nan_count = 0;

  SyntheticScene() {
    const Eigen::Vector3d f(std::cos(kPitchRad), 0.0, -std::sin(kPitchRad));
    const Eigen::Vector3d r(0.0, -1.0, 0.0);
    world_R_camera.col(0) = r;
    world_R_camera.col(1) = f.cross(r);
    world_R_camera.col(2) = f;
  }
  void add(const Eigen::Vector3d& world_point) {
    Eigen::Vector3d p = world_R_camera.transpose() * (world_point - world_t_camera);
    for (int k = 0; k < 3; ++k) p[k] += 0.003 * coseek::standard_normal(rng);
    if (coseek::uniform01(rng) < 0.05) {  // invalid pixels
      cloud.points.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f);
      ++nan_count;
      return;
    }
    cloud.points.push_back(p.cast<float>());
  }
  void floor() {
    for (double x = 0.6; x <= 4.0; x += 0.02)
      for (double y = -2.0; y <= 2.0; y += 0.02) add({x, y, 0.0});
  }
  void wall() {
    for (double y = -2.0; y <= 2.0; y += 0.02)
      for (double z = 0.0; z <= 2.5; z += 0.02) add({4.0, y, z});
  }
  void table() {
    for (double x = 1.5; x <= 2.5 + 1e-9; x += 0.01)
      for (double y = -0.6; y <= 0.4 + 1e-9; y += 0.01) add({x, y, kTableZ});
    for (double lx : {1.53, 2.47})
      for (double ly : {-0.57, 0.37})
        for (double z = 0.0; z < kTableZ - 0.02; z += 0.01)
          for (double a = 0; a < 2 * kPi; a += kPi / 4)
            add({lx + 0.02 * std::cos(a), ly + 0.02 * std::sin(a), z});
  }
  void box() {
    const double x0 = 1.9, x1 = 2.1, y0 = -0.18, y1 = -0.02, z0 = kTableZ, z1 = kTableZ + 0.25;
    for (double x = x0; x <= x1 + 1e-9; x += 0.01)
      for (double y = y0; y <= y1 + 1e-9; y += 0.01) add({x, y, z1});
    for (double z = z0 + 0.01; z <= z1 + 1e-9; z += 0.01) {
      for (double x = x0; x <= x1 + 1e-9; x += 0.01) {
        add({x, y0, z});
        add({x, y1, z});
      }
      for (double y = y0; y <= y1 + 1e-9; y += 0.01) {
        add({x0, y, z});
        add({x1, y, z});
      }
    }
  }
};

TEST(Tabletop, SyntheticTableHeightPolygonAndObject) {
  SyntheticScene s;
  s.floor();
  s.table();
  s.box();
  const TabletopResult r = detect_tabletops(s.cloud, false, 0, 0);
  EXPECT_EQ(r.points_nonfinite, s.nan_count);
  ASSERT_TRUE(r.floor_plane_sensor.has_value());
  EXPECT_EQ(r.frame, "floor");
  const Eigen::Vector3d world_up_in_camera =
      s.world_R_camera.transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_LT(angle_deg(r.up_sensor, world_up_in_camera), 1.0);
  EXPECT_NEAR(*r.camera_height_m, SyntheticScene::kCameraHeightM, 0.01);
  ASSERT_EQ(r.tables.size(), 1u);
  const Tabletop& t = r.tables[0];
  ASSERT_TRUE(t.top_height_m.has_value());
  EXPECT_NEAR(*t.top_height_m, SyntheticScene::kTableZ, 0.01);
  EXPECT_NEAR(t.area_m2, 1.0, 0.05);
  EXPECT_LT(angle_deg(t.plane_sensor.head<3>(), r.up_sensor), 2.0);
  // The floor frame's x is the camera's forward direction on the floor, its origin the camera's
  // foot: here the world frame itself. Every vertex lies on the rectangle's boundary.
  for (const auto& v : t.polygon_floor) {
    EXPECT_GE(v.x(), 1.5 - 0.02);
    EXPECT_LE(v.x(), 2.5 + 0.02);
    EXPECT_GE(v.y(), -0.6 - 0.02);
    EXPECT_LE(v.y(), 0.4 + 0.02);
    const double to_edge = std::min({std::abs(v.x() - 1.5), std::abs(v.x() - 2.5),
                                     std::abs(v.y() + 0.6), std::abs(v.y() - 0.4)});
    EXPECT_LT(to_edge, 0.02) << v.transpose();
  }
  EXPECT_TRUE(geometry::point_in_polygon(t.polygon_floor, {1.52, -0.58}));
  EXPECT_TRUE(geometry::point_in_polygon(t.polygon_floor, {2.48, 0.38}));
  EXPECT_FALSE(geometry::point_in_polygon(t.polygon_floor, {2.55, 0.0}));
  ASSERT_EQ(t.objects.size(), 1u);
  const TabletopObject& box = t.objects[0];
  EXPECT_NEAR(box.centroid_floor.x(), 2.0, 0.02);
  EXPECT_NEAR(box.centroid_floor.y(), -0.1, 0.02);
  EXPECT_NEAR(box.height_m, 0.25, 0.015);
  EXPECT_NEAR(box.min_floor.x(), 1.9, 0.02);
  EXPECT_NEAR(box.max_floor.y(), -0.02, 0.02);
  EXPECT_NEAR(box.max_floor.z(), SyntheticScene::kTableZ + 0.25, 0.015);
}

TEST(Tabletop, UnorganizedAndOrganizedInputsAgree) {
  SyntheticScene s;
  s.floor();
  s.table();
  s.box();
  // Pad to a width x height organization with NaNs: the same points, the same answer.
  Cloud padded = s.cloud;
  const int width = 100;
  const int height = static_cast<int>((padded.size() + width - 1) / width);
  padded.points.resize(static_cast<std::size_t>(width) * height,
                       Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  const TabletopResult a = detect_tabletops(s.cloud, false, 0, 0);
  const TabletopResult b = detect_tabletops(padded, true, width, height);
  // The NaN counts differ, the detections do not.
  ASSERT_EQ(a.tables.size(), b.tables.size());
  for (std::size_t i = 0; i < a.tables.size(); ++i) {
    EXPECT_EQ(a.tables[i].polygon_floor, b.tables[i].polygon_floor);
    EXPECT_EQ(a.tables[i].objects.size(), b.tables[i].objects.size());
  }
  EXPECT_THROW((void)detect_tabletops(s.cloud, true, width, height + 5), Error);
}

TEST(Tabletop, FloorAndWallGiveNoTableWithAReason) {
  SyntheticScene s;
  s.floor();
  s.wall();
  const TabletopResult r = detect_tabletops(s.cloud, false, 0, 0);
  ASSERT_TRUE(r.floor_plane_sensor.has_value());
  EXPECT_NEAR(*r.camera_height_m, SyntheticScene::kCameraHeightM, 0.01);
  EXPECT_TRUE(r.tables.empty());
  ASSERT_FALSE(r.reasons.empty());
  EXPECT_NE(r.reasons.back().find("no table"), std::string::npos);
  const std::string json = tabletops_to_json(r, "floor_wall");
  EXPECT_NE(json.find("\"desks\": []"), std::string::npos);
}

TEST(Tabletop, OnlyNaNsAndBadOptionsAreErrors) {
  Cloud nan_cloud;
  nan_cloud.points.assign(640, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_THROW((void)detect_tabletops(nan_cloud, true, 32, 20), Error);
  EXPECT_THROW((void)detect_tabletops(Cloud{}, false, 0, 0), Error);
  TabletopOptions bad;
  bad.max_table_height_m = 0.3;
  EXPECT_THROW(validate(bad), Error);
}

// --- real captures ---

fs::path real_file(const std::string& name) {
  const char* env = std::getenv("COSEEK_REAL_DATA");
  const fs::path dir = env && *env ? fs::path(env) : fs::path(COSEEK_REAL_DATA_DEFAULT);
  return dir / name;
}

#define LOAD_REAL_OR_SKIP(var, name)                                                          \
  const fs::path var##_path = real_file(name);                                                \
  if (!fs::exists(var##_path))                                                                \
    GTEST_SKIP() << "real capture " << var##_path                                             \
                 << " not found (set COSEEK_REAL_DATA to the folder with the real captures)"; \
  const datasets::PcdCloud var = datasets::read_pcd(var##_path)

TabletopResult detect(const datasets::PcdCloud& pcd, Cloud* cloud_out = nullptr) {
  Cloud cloud;
  cloud.points = pcd.points;
  cloud.colors = pcd.rgb;
  TabletopResult r = detect_tabletops(cloud, pcd.organized(), pcd.width, pcd.height);
  if (cloud_out) *cloud_out = std::move(cloud);
  return r;
}

TEST(TabletopReal, OfficeDeskAboveTheFloor) {
  LOAD_REAL_OR_SKIP(pcd, "office1.pcd");
  const TabletopResult r = detect(pcd);
  ASSERT_TRUE(r.floor_plane_sensor.has_value()) << r.floor_reason;
  EXPECT_EQ(r.up_source, "floor");
  // The camera looks roughly forward: up is near the optical frame's -y.
  EXPECT_LT(angle_deg(r.up_sensor, {0.0, -1.0, 0.0}), 45.0);
  int desks_in_band = 0;
  for (const auto& t : r.tables) {
    EXPECT_LT(angle_deg(t.plane_sensor.head<3>(), r.up_sensor), 10.0);
    ASSERT_TRUE(t.top_height_m.has_value());
    if (*t.top_height_m >= 0.6 && *t.top_height_m <= 0.9) ++desks_in_band;
  }
  EXPECT_EQ(desks_in_band, 1);
  ASSERT_FALSE(r.tables.empty());
  EXPECT_GE(*r.tables[0].top_height_m, 0.6);
  EXPECT_LE(*r.tables[0].top_height_m, 0.9);
  EXPECT_GT(r.tables[0].area_m2, 0.3);
}

TEST(TabletopReal, MugStandsInsideTheTablePolygon) {
  LOAD_REAL_OR_SKIP(pcd, "table_scene_mug_stereo_textured.pcd");
  const TabletopResult r = detect(pcd);
  ASSERT_FALSE(r.tables.empty()) << (r.reasons.empty() ? "" : r.reasons.back());
  const Tabletop& t = r.tables[0];
  EXPECT_LT(angle_deg(t.plane_sensor.head<3>(), r.up_sensor), 10.0);
  ASSERT_FALSE(t.objects.empty());
  // The mug: the largest object, a few cm to ~15 cm high.
  const TabletopObject& mug = t.objects[0];
  EXPECT_GT(mug.height_m, 0.05);
  EXPECT_LT(mug.height_m, 0.2);
  EXPECT_GT(mug.point_count, 50u);
  // Its footprint: every point projected onto the table plane lies inside the table polygon.
  for (const auto& p : mug.points_sensor) {
    const Eigen::Vector3d q = p.cast<double>();
    const Eigen::Vector3d on_plane =
        q - (t.plane_sensor.head<3>().dot(q) + t.plane_sensor[3]) * t.plane_sensor.head<3>();
    EXPECT_TRUE(
        geometry::point_in_polygon(t.polygon_floor, (r.floor_T_sensor * on_plane).head<2>()))
        << p.transpose();
  }
}

TEST(TabletopReal, RepeatedRunsGiveIdenticalJson) {
  LOAD_REAL_OR_SKIP(pcd, "table_scene_mug_stereo_textured.pcd");
  const std::string a = tabletops_to_json(detect(pcd), "mug");
  const std::string b = tabletops_to_json(detect(pcd), "mug");
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace coseek::perception
