// The simulated RGB-D camera and laser against analytic answers on small scenes built in code.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "coseek/core/random.hpp"
#include "coseek/geometry/pose.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensor_poses.hpp"
#include "coseek/sim/sensors.hpp"

namespace coseek::sim {
namespace {

using geometry::kPi;
using geometry::Pose2;

constexpr double kWallThickness = 0.1;

Wall make_wall(Eigen::Vector2d from, Eigen::Vector2d to, double height_m = 2.5) {
  Wall w;
  w.from = from;
  w.to = to;
  w.thickness_m = kWallThickness;
  w.height_m = height_m;
  return w;
}

// Four walls whose centre lines form the rectangle [x0, x1] x [y0, y1].
void add_room(Scene& scene, double x0, double y0, double x1, double y1) {
  scene.walls.push_back(make_wall({x0, y0}, {x1, y0}));
  scene.walls.push_back(make_wall({x1, y0}, {x1, y1}));
  scene.walls.push_back(make_wall({x1, y1}, {x0, y1}));
  scene.walls.push_back(make_wall({x0, y1}, {x0, y0}));
}

CameraOptions noiseless_camera() {
  CameraOptions c;
  c.depth_noise = false;
  return c;
}

LaserOptions noiseless_laser() {
  LaserOptions l;
  l.noise = false;
  return l;
}

// A camera at (0, 0) looking along +x, horizontal, optical centre 1.0 m above the floor.
Eigen::Isometry3d camera_along_x() { return camera_pose(Pose2{0.0, 0.0, 0.0}, 0.0, 0.0); }

// A wide, tall wall whose near face is the plane x = near_face_x.
Scene wall_facing_camera(double near_face_x, double height_m = 2.5) {
  Scene scene;
  const double cx = near_face_x + 0.5 * kWallThickness;
  scene.walls.push_back(make_wall({cx, -30.0}, {cx, 30.0}, height_m));
  return scene;
}

TEST(CameraPose, AxesFollowPanAndTilt) {
  const Pose2 base{1.0, 2.0, 0.5};
  const double pan = 0.3, tilt = -0.2;
  HeadOptions head;
  head.forward_offset_m = 0.1;
  const Eigen::Isometry3d t = camera_pose(base, pan, tilt, head);
  const double h = base.yaw + pan;
  const Eigen::Vector3d forward(std::cos(tilt) * std::cos(h), std::cos(tilt) * std::sin(h),
                                std::sin(tilt));
  const Eigen::Vector3d right(std::sin(h), -std::cos(h), 0.0);
  EXPECT_TRUE(t.linear().col(2).isApprox(forward, 1e-12));
  EXPECT_TRUE(t.linear().col(0).isApprox(right, 1e-12));
  EXPECT_NEAR(t.linear().determinant(), 1.0, 1e-12);
  // y (down) = z cross x for a right-handed optical frame.
  EXPECT_TRUE(t.linear().col(1).isApprox(t.linear().col(2).cross(t.linear().col(0)), 1e-12));
  EXPECT_LT(t.linear().col(1).z(), 0.0);
  EXPECT_NEAR(t.translation().x(), 1.0 + 0.1 * std::cos(0.5), 1e-12);
  EXPECT_NEAR(t.translation().y(), 2.0 + 0.1 * std::sin(0.5), 1e-12);
  EXPECT_NEAR(t.translation().z(), head.mount_height_m, 1e-12);
  // Beyond its limits the head stops.
  const Eigen::Isometry3d low = camera_pose(base, 0.0, -3.0, head);
  EXPECT_NEAR(std::asin(low.linear().col(2).z()), head.min_tilt_rad, 1e-9);
}

TEST(Renderer, WallAtKnownDistanceHasConstantDepth) {
  // At 3 m the lowest rows (rays more than atan(1 / 3) below the axis) see the floor first.
  const double d = 3.0;
  const ScenePrimitives prims = build_primitives(wall_facing_camera(d), {});
  const Renderer renderer(prims, noiseless_camera());
  coseek::Rng rng(1);
  const Eigen::Isometry3d pose = camera_along_x();
  const perception::RgbdFrame f = renderer.render_rgbd(pose, 1.5, rng);
  const perception::CameraIntrinsics& k = f.intrinsics;
  ASSERT_EQ(k.width, 640);
  ASSERT_EQ(k.height, 480);
  ASSERT_EQ(f.depth_m.size(), 640u * 480u);
  ASSERT_EQ(f.rgb.size(), 3u * 640u * 480u);
  ASSERT_EQ(f.labels.size(), 640u * 480u);
  EXPECT_EQ(f.timestamp_s, 1.5);
  EXPECT_TRUE(f.world_T_camera.isApprox(pose));
  int wall = 0, floor = 0;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const std::size_t p = f.pixel(u, v);
      // Analytic: the ray (a, b, 1) in the optical frame drops b per metre forward; it meets the
      // floor (1 m below the camera) at forward distance 1 / b, else the wall at d.
      const double b = (v - k.cy) / k.fy;
      const bool sees_floor = b > 0 && 1.0 / b < d;
      if (std::abs(b) > 1e-9 && std::abs(1.0 / b - d) < 0.01) continue;  // the wall's foot
      if (sees_floor) {
        ++floor;
        EXPECT_EQ(label_kind(f.labels[p]), ElementKind::kFloor) << u << "," << v;
        const Eigen::Vector3d w = pose * k.back_project(u, v, f.depth_m[p]);
        EXPECT_GT(f.depth_m[p], 0.0f);
        EXPECT_NEAR(w.z(), 0.0, 1e-4);
        continue;
      }
      ++wall;
      ASSERT_EQ(f.labels[p], make_label(ElementKind::kWall, 0)) << u << "," << v;
      ASSERT_NEAR(f.depth_m[p], d, 1e-5) << u << "," << v;
      // The back-projected point lies on the wall at d / cos(angle to the optical axis).
      const Eigen::Vector3d c = k.back_project(u, v, f.depth_m[p]);
      const double a = (u - k.cx) / k.fx;
      const double cos_angle = 1.0 / std::sqrt(1.0 + a * a + b * b);
      EXPECT_NEAR(c.norm(), d / cos_angle, 1e-4);
      EXPECT_NEAR((pose * c).x(), d, 1e-4);
      EXPECT_GT(f.rgb[3 * p] + f.rgb[3 * p + 1] + f.rgb[3 * p + 2], 0);
    }
  }
  EXPECT_GT(wall, 200000);
  EXPECT_GT(floor, 1000);
}

TEST(Renderer, ImageSizesThatAreNotMultiplesOfTheTileAreFullyRendered) {
  CameraOptions cam = noiseless_camera();
  cam.intrinsics = perception::CameraIntrinsics::from_fov(101, 77, 58.0, 45.0);
  const Renderer renderer(build_primitives(wall_facing_camera(2.0, 10.0), {}), cam);
  coseek::Rng rng(1);
  const perception::RgbdFrame f = renderer.render_rgbd(camera_along_x(), 0.0, rng);
  ASSERT_EQ(f.depth_m.size(), 101u * 77u);
  for (int v = 0; v < 77; ++v) {
    for (int u = 0; u < 101; ++u) {
      ASSERT_NEAR(f.depth_m[f.pixel(u, v)], 2.0, 1e-5) << u << "," << v;
      ASSERT_EQ(f.labels[f.pixel(u, v)], make_label(ElementKind::kWall, 0));
    }
  }
}

TEST(Renderer, DepthOutsideRangeIsZeroButColourAndLabelRemain) {
  for (const double d : {0.3, 4.0}) {
    const ScenePrimitives prims = build_primitives(wall_facing_camera(d, 6.0), {});
    const Renderer renderer(prims, noiseless_camera());
    coseek::Rng rng(1);
    const perception::RgbdFrame f = renderer.render_rgbd(camera_along_x(), 0.0, rng);
    const std::size_t p = f.pixel(320, 200);
    EXPECT_EQ(f.labels[p], make_label(ElementKind::kWall, 0)) << d;
    EXPECT_GT(f.rgb[3 * p], 0) << d;
    std::size_t nonzero = 0;
    for (float z : f.depth_m) nonzero += z != 0.0f;
    // At 4 m the floor is still seen within range in the lowest rows; at 0.3 m nothing is.
    if (d < 0.5) {
      EXPECT_EQ(nonzero, 0u);
    }
    for (int v = 0; v < 300; ++v) {
      for (int u = 0; u < 640; u += 7) EXPECT_EQ(f.depth_m[f.pixel(u, v)], 0.0f) << d;
    }
  }
}

TEST(Renderer, NothingHitGivesEmptyPixels) {
  // Looking up into an empty sky: no geometry, no depth, label 0, black.
  const ScenePrimitives prims = build_primitives(wall_facing_camera(2.0), {});
  const Renderer renderer(prims, noiseless_camera());
  coseek::Rng rng(1);
  const perception::RgbdFrame f =
      renderer.render_rgbd(camera_pose(Pose2{0.0, 0.0, kPi}, 0.0, 0.5), 0.0, rng);
  const std::size_t p = f.pixel(320, 10);
  EXPECT_EQ(f.labels[p], 0);
  EXPECT_EQ(f.depth_m[p], 0.0f);
  EXPECT_EQ(f.rgb[3 * p] + f.rgb[3 * p + 1] + f.rgb[3 * p + 2], 0);
}

TEST(Renderer, DeskEdgesProjectToTheirColumns) {
  // Desk front face at x = 1.4, |y| <= 0.35, z in [0.69, 0.72]; the camera looks straight at it,
  // so its vertical edges project to pixel columns cx -+ fx * 0.35 / 1.4.
  Scene scene = wall_facing_camera(5.0);
  Desk desk;
  desk.id = 7;
  desk.center = {2.0, 0.0};
  desk.size_m = {1.2, 0.7};
  scene.desks.push_back(desk);
  const Renderer renderer(build_primitives(scene, {}), noiseless_camera());
  coseek::Rng rng(1);
  const perception::RgbdFrame f = renderer.render_rgbd(camera_along_x(), 0.0, rng);
  const perception::CameraIntrinsics& k = f.intrinsics;
  const double u_left = k.cx - k.fx * 0.35 / 1.4, u_right = k.cx + k.fx * 0.35 / 1.4;
  const double z_mid = 0.705;
  const int v = static_cast<int>(std::lround(k.cy + k.fy * (1.0 - z_mid) / 1.4));
  const Label top = make_label(ElementKind::kDeskTop, 7);
  int first = -1, last = -1;
  for (int u = 0; u < k.width; ++u) {
    const std::size_t p = f.pixel(u, v);
    if (f.labels[p] == top) {
      if (first < 0) first = u;
      last = u;
      EXPECT_NEAR(f.depth_m[p], 1.4, 1e-5);
    }
  }
  EXPECT_EQ(first, static_cast<int>(std::ceil(u_left)));
  EXPECT_EQ(last, static_cast<int>(std::floor(u_right)));
  // The upper surface is seen above the front edge, the floor or legs below the face.
  const int v_top = static_cast<int>(std::floor(k.cy + k.fy * (1.0 - 0.72) / 1.4)) - 3;
  EXPECT_EQ(f.labels[f.pixel(320, v_top)], top);
}

TEST(Renderer, LabelsIdentifyTargetAndPerson) {
  Scene scene = wall_facing_camera(6.0);
  Desk desk;
  desk.id = 3;
  desk.center = {2.0, 0.0};
  scene.desks.push_back(desk);
  Target apple;
  apple.desk_id = 3;
  apple.radius_m = 0.04;
  apple.center = {1.8, 0.2, desk.top_height_m + apple.radius_m};
  const Renderer renderer(build_primitives(scene, {apple}), noiseless_camera());
  coseek::Rng rng(1);
  const Eigen::Isometry3d pose = camera_pose(Pose2{0.0, 0.0, 0.0}, 0.0, -0.3);
  perception::RgbdFrame f = renderer.render_rgbd(pose, 0.0, rng);
  const perception::CameraIntrinsics& k = f.intrinsics;
  const Eigen::Vector3d c = pose.inverse() * apple.center;
  const Eigen::Vector2d px = k.project(c);
  const std::size_t p =
      f.pixel(static_cast<int>(std::lround(px.x())), static_cast<int>(std::lround(px.y())));
  EXPECT_EQ(f.labels[p], make_label(ElementKind::kTarget, 0));
  // The near side of the apple: depth between the centre's depth minus the radius and the centre.
  EXPECT_GT(f.depth_m[p], c.z() - apple.radius_m - 1e-4);
  EXPECT_LT(f.depth_m[p], c.z());
  // Red apple.
  EXPECT_GT(f.rgb[3 * p], 2 * f.rgb[3 * p + 1]);
  EXPECT_GT(f.rgb[3 * p], 2 * f.rgb[3 * p + 2]);
  // A desk top pixel beside the apple.
  const Eigen::Vector2d beside = k.project(pose.inverse() * Eigen::Vector3d(1.8, -0.2, 0.72));
  EXPECT_EQ(f.labels[f.pixel(static_cast<int>(std::lround(beside.x())),
                             static_cast<int>(std::lround(beside.y())))],
            make_label(ElementKind::kDeskTop, 3));
}

TEST(Renderer, SetPersonAddsMovesAndRemovesThePerson) {
  Scene scene = wall_facing_camera(5.0);
  Renderer renderer(build_primitives(scene, {}), noiseless_camera(), noiseless_laser());
  coseek::Rng rng(1);
  const Eigen::Isometry3d pose = camera_along_x();
  const PersonShape shape;
  // Pixel (320, 240) looks almost along +x at 1 m height: it meets the body cylinder.
  const int u = 320, v = 240;
  auto depth_to_cylinder = [&](const perception::RgbdFrame& f, const Eigen::Vector2d& centre) {
    const Eigen::Vector3d dir = pose.linear() * f.intrinsics.back_project(u, v, 1.0);
    // Solve |o + t dir - c|^2 = r^2 in the plane; t is the depth (dir has optical z = 1).
    const Eigen::Vector2d o(0.0, 0.0), dxy = dir.head<2>();
    const Eigen::Vector2d q = o - centre;
    const double a = dxy.squaredNorm(), b = q.dot(dxy),
                 cc = q.squaredNorm() - shape.body_radius_m * shape.body_radius_m;
    return (-b - std::sqrt(b * b - a * cc)) / a;
  };
  perception::RgbdFrame before = renderer.render_rgbd(pose, 0.0, rng);
  EXPECT_EQ(label_kind(before.labels[before.pixel(u, v)]), ElementKind::kWall);

  renderer.set_person(Eigen::Vector2d(3.0, 0.0), shape);
  perception::RgbdFrame with = renderer.render_rgbd(pose, 0.0, rng);
  const std::size_t p = with.pixel(u, v);
  EXPECT_EQ(with.labels[p], make_label(ElementKind::kPerson, 0));
  EXPECT_NEAR(with.depth_m[p], depth_to_cylinder(with, {3.0, 0.0}), 1e-4);
  // Clothing colour: green dominates.
  EXPECT_GT(with.rgb[3 * p + 1], with.rgb[3 * p]);
  EXPECT_GT(with.rgb[3 * p + 1], with.rgb[3 * p + 2]);
  // The head above the body.
  const Eigen::Vector2d head_px = with.intrinsics.project(
      pose.inverse() * Eigen::Vector3d(3.0, 0.0, shape.body_height_m + shape.head_radius_m));
  const std::size_t ph = with.pixel(static_cast<int>(std::lround(head_px.x())),
                                    static_cast<int>(std::lround(head_px.y())));
  EXPECT_EQ(with.labels[ph], make_label(ElementKind::kPerson, 0));
  // The laser sees the body straight ahead (beam 540 has bearing 0).
  const mapping::LaserScan s = renderer.scan(Pose2{0.0, 0.0, 0.0}, 0.0, rng);
  EXPECT_NEAR(s.bearing(540), 0.0, 1e-12);
  EXPECT_NEAR(s.ranges_m[540], 3.0 - shape.body_radius_m, 1e-4);

  // Moved aside: the pixel sees the wall again; the new place shows the person.
  renderer.set_person(Eigen::Vector2d(3.0, 1.0), shape);
  perception::RgbdFrame moved = renderer.render_rgbd(pose, 0.0, rng);
  EXPECT_EQ(label_kind(moved.labels[p]), ElementKind::kWall);
  const Eigen::Vector2d side =
      moved.intrinsics.project(pose.inverse() * Eigen::Vector3d(3.0, 1.0, 1.0));
  EXPECT_EQ(label_kind(moved.labels[moved.pixel(static_cast<int>(std::lround(side.x())),
                                                static_cast<int>(std::lround(side.y())))]),
            ElementKind::kPerson);

  // Behind the camera: not in the image.
  renderer.set_person(Eigen::Vector2d(-2.0, 0.0), shape);
  perception::RgbdFrame behind = renderer.render_rgbd(pose, 0.0, rng);
  for (std::uint16_t l : behind.labels) ASSERT_NE(label_kind(l), ElementKind::kPerson);

  renderer.set_person(std::nullopt);
  perception::RgbdFrame after = renderer.render_rgbd(pose, 0.0, rng);
  EXPECT_EQ(after.depth_m, before.depth_m);
  EXPECT_EQ(after.labels, before.labels);
  EXPECT_EQ(after.rgb, before.rgb);
  const mapping::LaserScan s2 = renderer.scan(Pose2{0.0, 0.0, 0.0}, 0.0, rng);
  EXPECT_NEAR(s2.ranges_m[540], 5.0, 1e-4);
}

TEST(Renderer, PersonBesideTheCameraIsCutAtTheImageEdge) {
  // The person's box straddles the camera plane: it must still appear at the image border.
  Scene scene = wall_facing_camera(5.0);
  Renderer renderer(build_primitives(scene, {}), noiseless_camera());
  renderer.set_person(Eigen::Vector2d(0.2, -0.25));
  coseek::Rng rng(1);
  const perception::RgbdFrame f = renderer.render_rgbd(camera_along_x(), 0.0, rng);
  EXPECT_EQ(label_kind(f.labels[f.pixel(639, 240)]), ElementKind::kPerson);
  EXPECT_EQ(label_kind(f.labels[f.pixel(0, 240)]), ElementKind::kWall);
}

// Distance from `o` along unit `dir` to the boundary of the axis-aligned rectangle containing o.
double exit_distance(const Eigen::Vector2d& o, const Eigen::Vector2d& dir, double x_lo, double x_hi,
                     double y_lo, double y_hi) {
  double t = std::numeric_limits<double>::infinity();
  if (dir.x() > 0) t = std::min(t, (x_hi - o.x()) / dir.x());
  if (dir.x() < 0) t = std::min(t, (x_lo - o.x()) / dir.x());
  if (dir.y() > 0) t = std::min(t, (y_hi - o.y()) / dir.y());
  if (dir.y() < 0) t = std::min(t, (y_lo - o.y()) / dir.y());
  return t;
}

// Entry distance of the ray into the axis-aligned rectangle of half sizes h at c, or infinity.
double box_entry(const Eigen::Vector2d& o, const Eigen::Vector2d& dir, const Eigen::Vector2d& c,
                 const Eigen::Vector2d& half) {
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 2; ++i) {
    const double h = half[i];
    if (std::abs(dir[i]) < 1e-15) {
      if (std::abs(o[i] - c[i]) > h) return std::numeric_limits<double>::infinity();
      continue;
    }
    double a = (c[i] - h - o[i]) / dir[i], b = (c[i] + h - o[i]) / dir[i];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 <= t1 ? t0 : std::numeric_limits<double>::infinity();
}

double square_entry(const Eigen::Vector2d& o, const Eigen::Vector2d& dir, const Eigen::Vector2d& c,
                    double h) {
  return box_entry(o, dir, c, Eigen::Vector2d(h, h));
}

TEST(Laser, BoxRoomRangesMatchTheAnalyticOnes) {
  Scene scene;
  add_room(scene, -2.0, -1.5, 3.0, 2.0);
  const Renderer renderer(build_primitives(scene, {}), noiseless_camera(), noiseless_laser());
  coseek::Rng rng(1);
  const Pose2 laser{0.2, -0.3, 0.7};
  const mapping::LaserScan s = renderer.scan(laser, 2.0, rng);
  ASSERT_EQ(s.ranges_m.size(), 1081u);
  EXPECT_EQ(s.timestamp_s, 2.0);
  EXPECT_NEAR(s.angle_min_rad, -0.75 * kPi, 1e-12);
  EXPECT_NEAR(s.angle_increment_rad, geometry::deg_to_rad(0.25), 1e-15);
  EXPECT_NEAR(s.bearing(1080), 0.75 * kPi, 1e-9);
  EXPECT_EQ(s.height_m, 0.3);
  EXPECT_EQ(s.range_min_m, 0.05);
  EXPECT_EQ(s.range_max_m, 20.0);
  const double h = 0.5 * kWallThickness;
  for (std::size_t i = 0; i < s.ranges_m.size(); ++i) {
    const double a = laser.yaw + s.bearing(i);
    const double expected = exit_distance(laser.position(), {std::cos(a), std::sin(a)}, -2.0 + h,
                                          3.0 - h, -1.5 + h, 2.0 - h);
    ASSERT_TRUE(s.is_return(i)) << i;
    EXPECT_NEAR(s.ranges_m[i], expected, 1e-4) << i;
  }
}

TEST(Laser, BeamsUnderADeskSeeOnlyTheLegs) {
  Scene scene;
  add_room(scene, -3.0, -3.0, 3.0, 3.0);
  Desk desk;
  desk.id = 1;
  desk.center = {1.5, 0.0};
  desk.size_m = {1.2, 0.7};
  scene.desks.push_back(desk);
  const Renderer renderer(build_primitives(scene, {}), noiseless_camera(), noiseless_laser());
  coseek::Rng rng(1);
  const Pose2 laser{0.0, 0.0, 0.0};
  const mapping::LaserScan s = renderer.scan(laser, 0.0, rng);
  const double inset_x = 0.5 * desk.size_m.x() - 0.5 * desk.leg_width_m - 0.02;
  const double inset_y = 0.5 * desk.size_m.y() - 0.5 * desk.leg_width_m - 0.02;
  const double h = 0.5 * kWallThickness;
  int through_desk = 0, on_legs = 0;
  for (std::size_t i = 0; i < s.ranges_m.size(); ++i) {
    const double a = s.bearing(i);
    const Eigen::Vector2d dir(std::cos(a), std::sin(a));
    double expected = exit_distance(laser.position(), dir, -3.0 + h, 3.0 - h, -3.0 + h, 3.0 - h);
    double legs = std::numeric_limits<double>::infinity();
    for (int sx : {-1, 1}) {
      for (int sy : {-1, 1}) {
        const Eigen::Vector2d c = desk.center + Eigen::Vector2d(sx * inset_x, sy * inset_y);
        legs = std::min(legs, square_entry(laser.position(), dir, c, 0.5 * desk.leg_width_m));
      }
    }
    // Skip beams grazing a leg's corner, where float rounding decides.
    bool grazing = false;
    for (int sx : {-1, 1}) {
      for (int sy : {-1, 1}) {
        const Eigen::Vector2d c = desk.center + Eigen::Vector2d(sx * inset_x, sy * inset_y);
        const double in = square_entry(laser.position(), dir, c, 0.5 * desk.leg_width_m + 1e-4);
        const double out = square_entry(laser.position(), dir, c, 0.5 * desk.leg_width_m - 1e-4);
        grazing |= std::isfinite(in) != std::isfinite(out);
      }
    }
    if (grazing) continue;
    if (std::isfinite(legs)) ++on_legs;
    expected = std::min(expected, legs);
    EXPECT_NEAR(s.ranges_m[i], expected, 1e-4) << i;
    // Beams that pass under the top and beyond its footprint: the top is not seen.
    const double top = box_entry(laser.position(), dir, desk.center, 0.5 * desk.size_m);
    if (std::isfinite(top) && s.ranges_m[i] > top + 0.05) ++through_desk;
  }
  EXPECT_GT(through_desk, 20);
  EXPECT_GT(on_legs, 5);
}

TEST(Laser, OpenDoorwayGivesNoReturn) {
  // The +x wall has a 1 m doorway at y in [-0.5, 0.5]; nothing lies beyond it.
  Scene scene;
  scene.walls.push_back(make_wall({-2.0, -2.0}, {2.0, -2.0}));
  scene.walls.push_back(make_wall({2.0, -2.0}, {2.0, -0.55}));
  scene.walls.push_back(make_wall({2.0, 0.55}, {2.0, 2.0}));
  scene.walls.push_back(make_wall({2.0, 2.0}, {-2.0, 2.0}));
  scene.walls.push_back(make_wall({-2.0, 2.0}, {-2.0, -2.0}));
  const Renderer renderer(build_primitives(scene, {}), noiseless_camera(), noiseless_laser());
  coseek::Rng rng(1);
  const Pose2 laser{0.0, 0.1, 0.0};
  const mapping::LaserScan s = renderer.scan(laser, 0.0, rng);
  const double h = 0.5 * kWallThickness;
  int open = 0, walls = 0;
  for (std::size_t i = 0; i < s.ranges_m.size(); ++i) {
    const double a = s.bearing(i);
    const Eigen::Vector2d dir(std::cos(a), std::sin(a));
    const double t = exit_distance(laser.position(), dir, -2.0 + h, 2.0 - h, -2.0 + h, 2.0 - h);
    const Eigen::Vector2d exit = laser.position() + t * dir;
    const bool at_door_face = exit.x() > 2.0 - h - 1e-9;
    if (at_door_face && dir.x() > 0) {
      // Where the beam crosses the wall's slab [2 - h, 2 + h].
      const double y_in = exit.y(), y_out = exit.y() + (2 * h) * dir.y() / dir.x();
      const double gap = 0.5 - 1e-3;
      if (std::abs(y_in) < gap && std::abs(y_out) < gap) {
        ++open;
        EXPECT_FALSE(s.is_return(i)) << i;
        EXPECT_EQ(s.ranges_m[i], mapping::LaserScan::no_return()) << i;
        continue;
      }
      if (std::abs(y_in) < 0.5 + 1e-3) continue;  // the doorway's jambs
    }
    ++walls;
    EXPECT_NEAR(s.ranges_m[i], t, 1e-4) << i;
  }
  EXPECT_GT(open, 50);
  EXPECT_GT(walls, 800);
}

TEST(Laser, TooCloseIsInvalidAndBeyondMaxIsNoReturn) {
  Scene scene;
  add_room(scene, -1.0, -1.0, 1.0, 1.0);
  LaserOptions opts = noiseless_laser();
  opts.range_max_m = 0.9;
  const Renderer renderer(build_primitives(scene, {}), noiseless_camera(), opts);
  coseek::Rng rng(1);
  // 0.02 m from the +x wall's face.
  const mapping::LaserScan s = renderer.scan(Pose2{0.93, 0.0, 0.0}, 0.0, rng);
  EXPECT_TRUE(std::isnan(s.ranges_m[540]));
  EXPECT_FALSE(s.is_return(540));
  // Straight back: the -x wall face is 1.88 m away, beyond the 0.9 m maximum.
  const mapping::LaserScan back = renderer.scan(Pose2{0.93, 0.0, kPi}, 0.0, rng);
  EXPECT_EQ(back.ranges_m[540], mapping::LaserScan::no_return());
}

TEST(Noise, DepthErrorFollowsTheAxialModel) {
  CameraOptions cam;
  for (const double d : {0.8, 1.5, 2.5, 3.2}) {
    const Renderer renderer(build_primitives(wall_facing_camera(d, 10.0), {}), cam);
    coseek::Rng rng(coseek::derive_seed(5, "depth-noise"));
    const perception::RgbdFrame f = renderer.render_rgbd(camera_along_x(), 0.0, rng);
    double sum = 0.0, sum2 = 0.0;
    std::size_t n = 0;
    for (std::size_t p = 0; p < f.depth_m.size(); ++p) {
      if (label_kind(f.labels[p]) != ElementKind::kWall || f.depth_m[p] == 0.0f) continue;
      const double e = f.depth_m[p] - d;
      sum += e;
      sum2 += e * e;
      ++n;
    }
    ASSERT_GT(n, 100000u);
    const double sigma =
        cam.noise_a_m + cam.noise_b_per_m * (d - cam.noise_c_m) * (d - cam.noise_c_m);
    const double mean = sum / n;
    const double sd = std::sqrt(sum2 / n - mean * mean);
    EXPECT_NEAR(mean, 0.0, 5.0 * sigma / std::sqrt(static_cast<double>(n))) << d;
    EXPECT_NEAR(sd / sigma, 1.0, 0.01) << d;
  }
}

TEST(Noise, LaserErrorHasItsSigma) {
  Scene scene;
  add_room(scene, -2.0, -1.5, 3.0, 2.0);
  const LaserOptions opts;
  const Renderer renderer(build_primitives(scene, {}), noiseless_camera(), opts);
  const Renderer exact(build_primitives(scene, {}), noiseless_camera(), noiseless_laser());
  coseek::Rng rng(coseek::derive_seed(9, "laser"));
  const Pose2 laser{0.2, -0.3, 0.7};
  const mapping::LaserScan truth = exact.scan(laser, 0.0, rng);
  double sum = 0.0, sum2 = 0.0;
  int n = 0;
  for (int k = 0; k < 20; ++k) {
    const mapping::LaserScan s = renderer.scan(laser, 0.0, rng);
    for (std::size_t i = 0; i < s.ranges_m.size(); ++i) {
      const double e = static_cast<double>(s.ranges_m[i]) - truth.ranges_m[i];
      sum += e;
      sum2 += e * e;
      ++n;
    }
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 5.0 * opts.sigma_m / std::sqrt(n));
  EXPECT_NEAR(sd / opts.sigma_m, 1.0, 0.03);
}

Scene small_office() {
  Scene scene;
  add_room(scene, 0.0, 0.0, 6.0, 5.0);
  for (int i = 0; i < 3; ++i) {
    Desk d;
    d.id = i + 1;
    d.center = {1.5 + 1.6 * i, 3.5};
    d.yaw_rad = 0.2 * i;
    scene.desks.push_back(d);
  }
  Box shelf;
  shelf.center = {5.5, 1.0};
  shelf.yaw_rad = 0.4;
  scene.boxes.push_back(shelf);
  return scene;
}

TEST(Noise, SameSeedSameFramesDifferentSeedsDiffer) {
  const Scene scene = small_office();
  Renderer renderer(build_primitives(scene, {}));
  renderer.set_person(Eigen::Vector2d(3.0, 2.0));
  const Eigen::Isometry3d pose = camera_pose(Pose2{1.0, 1.0, 0.8}, 0.0, -0.4);
  coseek::Rng a(coseek::derive_seed(1, "camera")), b(coseek::derive_seed(1, "camera"));
  coseek::Rng c(coseek::derive_seed(2, "camera"));
  const perception::RgbdFrame fa = renderer.render_rgbd(pose, 0.0, a);
  const perception::RgbdFrame fb = renderer.render_rgbd(pose, 0.0, b);
  const perception::RgbdFrame fc = renderer.render_rgbd(pose, 0.0, c);
  EXPECT_EQ(fa.depth_m, fb.depth_m);
  EXPECT_EQ(fa.rgb, fb.rgb);
  EXPECT_EQ(fa.labels, fb.labels);
  EXPECT_NE(fa.depth_m, fc.depth_m);
  EXPECT_EQ(fa.labels, fc.labels);
  const mapping::LaserScan sa = renderer.scan(Pose2{1.0, 1.0, 0.8}, 0.0, a);
  const mapping::LaserScan sb = renderer.scan(Pose2{1.0, 1.0, 0.8}, 0.0, b);
  const mapping::LaserScan sc = renderer.scan(Pose2{1.0, 1.0, 0.8}, 0.0, c);
  EXPECT_EQ(sa.ranges_m, sb.ranges_m);
  EXPECT_NE(sa.ranges_m, sc.ranges_m);
}

TEST(Renderer, ReusedFrameAndConcurrentCallsGiveIdenticalResults) {
  const Scene scene = small_office();
  Renderer renderer(build_primitives(scene, {}));
  renderer.set_person(Eigen::Vector2d(3.0, 2.0));
  const Eigen::Isometry3d pose = camera_pose(Pose2{1.0, 1.0, 0.8}, 0.2, -0.3);
  coseek::Rng r0(7);
  const perception::RgbdFrame reference = renderer.render_rgbd(pose, 0.0, r0);
  const mapping::LaserScan reference_scan = renderer.scan(Pose2{1.0, 1.0, 0.8}, 0.0, r0);

  perception::RgbdFrame reused;
  coseek::Rng r1(7);
  renderer.render_rgbd(camera_pose(Pose2{4.0, 2.0, 2.0}, 0.0, 0.0), 0.0, r1, reused);
  coseek::Rng r2(7);
  renderer.render_rgbd(pose, 0.0, r2, reused);
  EXPECT_EQ(reused.depth_m, reference.depth_m);
  EXPECT_EQ(reused.rgb, reference.rgb);
  EXPECT_EQ(reused.labels, reference.labels);

  // Two threads sharing the renderer const.
  std::vector<perception::RgbdFrame> frames(2);
  std::vector<mapping::LaserScan> scans(2);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&, t] {
      for (int rep = 0; rep < 3; ++rep) {
        coseek::Rng rng(7);
        frames[t] = renderer.render_rgbd(pose, 0.0, rng);
        scans[t] = renderer.scan(Pose2{1.0, 1.0, 0.8}, 0.0, rng);
      }
    });
  }
  for (std::thread& th : threads) th.join();
  for (int t = 0; t < 2; ++t) {
    EXPECT_EQ(frames[t].depth_m, reference.depth_m);
    EXPECT_EQ(frames[t].labels, reference.labels);
    EXPECT_EQ(scans[t].ranges_m, reference_scan.ranges_m);
  }
}

// The renderer runs its per-pixel kernels in an AVX2 build where the CPU has it; the baseline
// build (COSEEK_RENDER_KERNELS=baseline) must give the same bytes, noise included. On a CPU
// without AVX2 both renderers below use the baseline build.
TEST(Renderer, BaselineAndAvx2KernelsGiveTheSameBytes) {
  Scene scene = small_office();
  std::vector<Target> apples;
  for (int i = 0; i < 3; ++i) {
    Target apple;
    apple.desk_id = i + 1;
    apple.radius_m = 0.04;
    apple.center = {1.4 + 1.6 * i, 3.4, scene.desks[i].top_height_m + apple.radius_m};
    apples.push_back(apple);
  }
  const ScenePrimitives primitives = build_primitives(scene, apples);
  ASSERT_EQ(setenv("COSEEK_RENDER_KERNELS", "baseline", 1), 0);
  Renderer baseline(primitives);
  ASSERT_EQ(unsetenv("COSEEK_RENDER_KERNELS"), 0);
  Renderer fast(primitives);
  for (Renderer* r : {&baseline, &fast}) r->set_person(Eigen::Vector2d(3.0, 2.2));
  const std::vector<Eigen::Isometry3d> poses = {
      camera_pose(Pose2{1.0, 1.0, 0.8}, 0.0, -0.4), camera_pose(Pose2{3.0, 1.2, 1.6}, 0.1, -0.2),
      camera_pose(Pose2{2.5, 2.0, 0.3}, 0.0, 0.0),  // the person fills most of the view
      camera_pose(Pose2{4.5, 1.5, 2.4}, -0.3, -0.6)};
  std::size_t curved = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    coseek::Rng ra(11 + i), rb(11 + i);
    const perception::RgbdFrame a = baseline.render_rgbd(poses[i], 0.0, ra);
    const perception::RgbdFrame b = fast.render_rgbd(poses[i], 0.0, rb);
    ASSERT_EQ(a.depth_m.size(), b.depth_m.size());
    EXPECT_EQ(std::memcmp(a.depth_m.data(), b.depth_m.data(), a.depth_m.size() * sizeof(float)), 0)
        << "pose " << i;
    EXPECT_EQ(a.rgb, b.rgb) << "pose " << i;
    EXPECT_EQ(a.labels, b.labels) << "pose " << i;
    for (std::uint16_t l : a.labels) {
      const ElementKind kind = label_kind(l);
      curved += kind == ElementKind::kTarget || kind == ElementKind::kPerson;
    }
  }
  // The views include the curved surfaces (apples, person), not only box faces.
  EXPECT_GT(curved, 1000u);
}

// The same with image widths that are not a multiple of the AVX2 build's eight pixels (its
// scalar tail at the end of each row) and of the noise's four-pixel groups, noise on and off.
TEST(Renderer, BaselineAndAvx2KernelsGiveTheSameBytesAtOddWidths) {
  const ScenePrimitives primitives = build_primitives(small_office(), {});
  for (const int width : {637, 85, 7}) {
    for (const bool noise : {true, false}) {
      CameraOptions cam;
      cam.depth_noise = noise;
      cam.intrinsics = perception::CameraIntrinsics::from_fov(width, 61, 58.0, 45.0);
      ASSERT_EQ(setenv("COSEEK_RENDER_KERNELS", "baseline", 1), 0);
      Renderer baseline(primitives, cam);
      ASSERT_EQ(unsetenv("COSEEK_RENDER_KERNELS"), 0);
      Renderer fast(primitives, cam);
      for (Renderer* r : {&baseline, &fast}) r->set_person(Eigen::Vector2d(3.0, 2.2));
      const Eigen::Isometry3d pose = camera_pose(Pose2{2.5, 2.0, 0.3}, 0.2, -0.1);
      coseek::Rng ra(5), rb(5);
      const perception::RgbdFrame a = baseline.render_rgbd(pose, 0.0, ra);
      const perception::RgbdFrame b = fast.render_rgbd(pose, 0.0, rb);
      ASSERT_EQ(a.depth_m.size(), b.depth_m.size());
      EXPECT_EQ(std::memcmp(a.depth_m.data(), b.depth_m.data(), a.depth_m.size() * sizeof(float)),
                0)
          << width << " " << noise;
      EXPECT_EQ(a.rgb, b.rgb) << width << " " << noise;
      EXPECT_EQ(a.labels, b.labels) << width << " " << noise;
      // The view shows the person and the room: not an empty frame.
      EXPECT_GT(std::count_if(a.labels.begin(), a.labels.end(),
                              [](Label l) { return label_kind(l) == ElementKind::kPerson; }),
                width / 4);
    }
  }
}

// Scans reuse the beam directions of the previous scan on the same thread while the heading is the
// same: a sequence of headings and positions gives the scans a fresh thread computes for each.
TEST(Laser, KeptBeamDirectionsGiveTheScansOfAFreshThread) {
  const Scene scene = small_office();
  Renderer renderer(build_primitives(scene, {}), noiseless_camera(), noiseless_laser());
  const std::vector<Pose2> poses = {{1.0, 1.0, 0.3}, {1.0, 1.0, 0.3}, {2.0, 1.5, 0.3},
                                    {2.0, 1.5, 1.2}, {1.0, 1.0, 0.3}, {3.0, 2.0, -2.0}};
  coseek::Rng rng(1);
  for (const Pose2& p : poses) {
    const mapping::LaserScan kept = renderer.scan(p, 0.0, rng);
    mapping::LaserScan fresh;
    std::thread([&] { fresh = renderer.scan(p, 0.0, rng); }).join();
    EXPECT_EQ(kept.ranges_m, fresh.ranges_m) << p.x << " " << p.y << " " << p.yaw;
  }
  // A different beam layout on the same thread and heading.
  LaserOptions coarse = noiseless_laser();
  coarse.step_deg = 1.0;
  Renderer other(build_primitives(scene, {}), noiseless_camera(), coarse);
  const mapping::LaserScan a = other.scan(poses[0], 0.0, rng);
  mapping::LaserScan b;
  std::thread([&] { b = other.scan(poses[0], 0.0, rng); }).join();
  EXPECT_EQ(a.ranges_m.size(), 271u);
  EXPECT_EQ(a.ranges_m, b.ranges_m);
}

TEST(Renderer, MovedRendererStillRenders) {
  const Scene scene = small_office();
  Renderer a(build_primitives(scene, {}), noiseless_camera());
  Renderer b(std::move(a));
  coseek::Rng rng(1);
  const perception::RgbdFrame f =
      b.render_rgbd(camera_pose(Pose2{1.0, 1.0, 0.8}, 0.0, 0.0), 0.0, rng);
  EXPECT_GT(std::count_if(f.depth_m.begin(), f.depth_m.end(), [](float z) { return z > 0; }), 1000);
  EXPECT_FALSE(b.camera_options().depth_noise);
}

TEST(SensorPoses, StartFirstThenFreeReachableFloor) {
  Scene scene = small_office();
  scene.robot_start = Pose2{0.8, 0.8, 0.3};
  // A closed box room inside the office: unreachable, no pose may land in it.
  add_room(scene, 3.0, 0.5, 4.5, 2.0);
  const ScenePrimitives prims = build_primitives(scene, {});
  const std::vector<SensorPose> poses = sample_sensor_poses(scene, prims, 200, 3);
  ASSERT_EQ(poses.size(), 200u);
  EXPECT_EQ(poses[0].base.x, 0.8);
  EXPECT_EQ(poses[0].base.yaw, 0.3);
  const SensorPoseOptions o;
  for (const SensorPose& p : poses) {
    const Eigen::Vector2d xy = p.base.position();
    EXPECT_FALSE(xy.x() > 3.0 && xy.x() < 4.5 && xy.y() > 0.5 && xy.y() < 2.0) << xy.transpose();
    // Clear of every wall and box by the clearance (up to the grid's half diagonal).
    for (const BoxPrimitive& b : prims.boxes) {
      if (label_kind(b.label) == ElementKind::kFloor) continue;
      const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
      const Eigen::Vector2d d = xy - b.center.head<2>();
      const double lx = std::max(std::abs(c * d.x() + s * d.y()) - b.half_extents.x(), 0.0);
      const double ly = std::max(std::abs(-s * d.x() + c * d.y()) - b.half_extents.y(), 0.0);
      ASSERT_GT(std::hypot(lx, ly), o.clearance_m - 0.5 * std::sqrt(2.0) * o.resolution_m)
          << xy.transpose();
    }
    EXPECT_LE(std::abs(p.pan_rad), o.max_abs_pan_rad);
    EXPECT_GE(p.tilt_rad, o.min_tilt_rad);
    EXPECT_LE(p.tilt_rad, o.max_tilt_rad);
  }
  const std::vector<SensorPose> again = sample_sensor_poses(scene, prims, 200, 3);
  const std::vector<SensorPose> other = sample_sensor_poses(scene, prims, 200, 4);
  EXPECT_EQ(again.back().base.x, poses.back().base.x);
  EXPECT_EQ(again.back().tilt_rad, poses.back().tilt_rad);
  EXPECT_NE(other.back().base.x, poses.back().base.x);
}

struct CommandResult {
  int exit_code = -1;
  std::string out;
};

CommandResult run_coseek(const std::string& args) {
  CommandResult r;
  FILE* pipe = ::popen((std::string(COSEEK_BIN) + " " + args + " 2>/dev/null").c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(BenchSensorsCommand, PrintsTimingsAsJson) {
  const CommandResult r = run_coseek("bench sensors --scene office --frames 4 --poses 3 --seed 2");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("scene"), "office");
  EXPECT_EQ(j.at("frames"), 4);
  EXPECT_EQ(j.at("poses"), 3);
  EXPECT_EQ(j.at("threads"), 1);
  EXPECT_EQ(j.at("laser_beams"), 1081);
  for (const char* key : {"rgbd_frame_ms", "laser_scan_ms", "rgbd_frame_new_buffers_ms"}) {
    const nlohmann::json& t = j.at(key);
    EXPECT_GT(t.at("median").get<double>(), 0.0) << key;
    EXPECT_LE(t.at("min").get<double>(), t.at("median").get<double>()) << key;
    EXPECT_LE(t.at("median").get<double>(), t.at("max").get<double>()) << key;
  }
  // Views over the office see something within the depth range.
  EXPECT_GT(j.at("valid_depth_fraction").get<double>(), 0.2);
}

TEST(BenchSensorsCommand, UnknownSceneIsBadInput) {
  const CommandResult r = run_coseek("bench sensors --scene no_such_scene --frames 1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
}

}  // namespace
}  // namespace coseek::sim
