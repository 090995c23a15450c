#include "coseek/sim/tour.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <set>

#include "coseek/core/error.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/sensors.hpp"

namespace coseek::sim {
namespace {

Wall wall(double x0, double y0, double x1, double y1) {
  Wall w;
  w.from = {x0, y0};
  w.to = {x1, y1};
  w.thickness_m = 0.1;
  w.height_m = 2.5;
  return w;
}

// A 7 m x 5 m room with three desks (one rotated), a shelf and a chair.
Scene small_scene() {
  Scene s;
  s.name = "small";
  s.walls = {wall(0, 0, 7, 0), wall(7, 0, 7, 5), wall(7, 5, 0, 5), wall(0, 5, 0, 0)};
  Desk d;
  d.id = 1;
  d.center = {1.5, 1.2};
  s.desks.push_back(d);
  d.id = 2;
  d.center = {5.0, 3.6};
  d.yaw_rad = 0.5;
  s.desks.push_back(d);
  d.id = 3;
  d.center = {1.5, 3.9};
  d.yaw_rad = 0.0;
  s.desks.push_back(d);
  Box shelf;
  shelf.name = "shelf";
  shelf.kind = "shelf";
  shelf.center = {3.5, 4.75};
  shelf.size_m = {1.5, 0.4, 1.8};
  s.boxes.push_back(shelf);
  Chair c;
  c.center = {1.5, 0.6};
  s.chairs.push_back(c);
  s.robot_start = {6.0, 0.8, geometry::kPi / 2};
  s.person_start = {5.5, 0.8, 0.0};
  return s;
}

Scene shipped(const std::string& name) {
  return load_scene(std::string(COSEEK_SOURCE_DIR) + "/datasets/scenes/" + name + ".yaml");
}

void check_tour(const Scene& scene) {
  const TourOptions options;
  const TourPlan plan = plan_tour(scene, options);
  const NavigationGrid nav = build_navigation_grid(scene, options.navigation);
  EXPECT_TRUE(plan.unviewable_desks.empty());
  ASSERT_EQ(plan.viewpoints.size(), scene.desks.size());
  ASSERT_EQ(plan.paths.size(), plan.viewpoints.size());

  // Viewpoints: free, reachable, at the asked distance, one per desk, facing it.
  std::set<int> ids;
  for (const Viewpoint& v : plan.viewpoints) {
    ids.insert(v.desk_id);
    EXPECT_TRUE(nav.free_at(v.base.position())) << "desk " << v.desk_id;
    EXPECT_TRUE(nav.reachable_at(v.base.position())) << "desk " << v.desk_id;
    EXPECT_GE(v.distance_to_edge_m, options.min_view_distance_m);
    EXPECT_LE(v.distance_to_edge_m, options.max_view_distance_m);
    const Desk& d = *scene.find_desk(v.desk_id);
    const Eigen::Vector2d to_desk = d.center - v.base.position();
    EXPECT_NEAR(geometry::wrap_angle(std::atan2(to_desk.y(), to_desk.x()) - v.base.yaw), 0.0, 1e-9);
  }
  EXPECT_EQ(ids.size(), scene.desks.size());

  // Paths: consecutive, and every leg on free cells.
  Eigen::Vector2d here = scene.robot_start.position();
  for (std::size_t i = 0; i < plan.paths.size(); ++i) {
    const auto& path = plan.paths[i];
    ASSERT_GE(path.size(), 2u);
    EXPECT_LT((path.front() - here).norm(), 1e-9);
    EXPECT_LT((path.back() - plan.viewpoints[i].base.position()).norm(), 1e-9);
    for (std::size_t k = 1; k < path.size(); ++k) {
      const double len = (path[k] - path[k - 1]).norm();
      for (double s = 0; s <= len; s += 0.005) {
        ASSERT_TRUE(nav.free_at(path[k - 1] + (path[k] - path[k - 1]) * (s / len)))
            << "path " << i << " leg " << k;
      }
    }
    here = path.back();
  }

  // The trajectory: on free cells, within speed, turn and head rate limits.
  const Trajectory& tr = plan.trajectory;
  ASSERT_GE(tr.samples.size(), 2u);
  for (double t = tr.start_s(); t <= tr.end_s(); t += 0.02) {
    ASSERT_TRUE(nav.free_at(tr.at(t).base.position())) << "t = " << t;
  }
  for (std::size_t i = 1; i < tr.samples.size(); ++i) {
    const auto& a = tr.samples[i - 1];
    const auto& b = tr.samples[i];
    const double dt = b.time_s - a.time_s;
    ASSERT_GT(dt, 0);
    EXPECT_LE((b.base.position() - a.base.position()).norm() / dt,
              options.motion.speed_mps * (1 + 1e-9));
    EXPECT_LE(std::abs(geometry::wrap_angle(b.base.yaw - a.base.yaw)) / dt,
              options.motion.turn_rate_rad_s * (1 + 1e-9));
    EXPECT_LE(std::abs(b.pan_rad - a.pan_rad) / dt, options.motion.head_rate_rad_s * (1 + 1e-9));
    EXPECT_LE(std::abs(b.tilt_rad - a.tilt_rad) / dt, options.motion.head_rate_rad_s * (1 + 1e-9));
  }

  // Every desk is seen: in some 2 Hz frame its top centre projects inside the image at a depth
  // the camera measures.
  const CameraOptions camera;
  const auto& k = camera.intrinsics;
  std::set<int> seen;
  for (double t = tr.start_s(); t <= tr.end_s(); t += 0.5) {
    const TrajectorySample s = tr.at(t);
    const Eigen::Isometry3d world_T_camera =
        camera_pose(s.base, s.pan_rad, s.tilt_rad, options.head);
    for (const Desk& d : scene.desks) {
      const Eigen::Vector3d p =
          world_T_camera.inverse() * Eigen::Vector3d(d.center.x(), d.center.y(), d.top_height_m);
      if (p.z() < k.min_depth_m || p.z() > k.max_depth_m) continue;
      const Eigen::Vector2d uv = k.project(p);
      if (uv.x() >= 0 && uv.y() >= 0 && uv.x() <= k.width - 1 && uv.y() <= k.height - 1) {
        seen.insert(d.id);
      }
    }
  }
  for (const Desk& d : scene.desks) EXPECT_TRUE(seen.count(d.id)) << "desk " << d.id << " unseen";

  // Nothing hides the desk from its viewpoint: rendered at the end of the dwell there, the pixel
  // of the top's centre shows that desk's top.
  CameraOptions quiet;
  quiet.depth_noise = false;
  const Renderer renderer(build_primitives(scene, {}), quiet);
  coseek::Rng rng(1);
  for (const Viewpoint& v : plan.viewpoints) {
    // The last sample standing at this viewpoint facing the desk.
    const TrajectorySample* at_view = nullptr;
    for (const auto& s : tr.samples) {
      if ((s.base.position() - v.base.position()).norm() < 1e-9 &&
          std::abs(geometry::wrap_angle(s.base.yaw - v.base.yaw)) < 1e-9) {
        at_view = &s;
      }
    }
    ASSERT_NE(at_view, nullptr) << "desk " << v.desk_id;
    EXPECT_NEAR(at_view->pan_rad, v.pan_rad, 1e-6);
    EXPECT_NEAR(at_view->tilt_rad, v.tilt_rad, 1e-6);
    const Eigen::Isometry3d world_T_camera =
        camera_pose(at_view->base, at_view->pan_rad, at_view->tilt_rad, options.head);
    const perception::RgbdFrame frame = renderer.render_rgbd(world_T_camera, 0.0, rng);
    const Desk& d = *scene.find_desk(v.desk_id);
    const Eigen::Vector2d uv = k.project(
        world_T_camera.inverse() * Eigen::Vector3d(d.center.x(), d.center.y(), d.top_height_m));
    ASSERT_TRUE(uv.x() >= 0 && uv.y() >= 0 && uv.x() <= k.width - 1 && uv.y() <= k.height - 1);
    const Label label = frame.labels[frame.pixel(static_cast<int>(std::lround(uv.x())),
                                                 static_cast<int>(std::lround(uv.y())))];
    EXPECT_EQ(label, make_label(ElementKind::kDeskTop, d.id)) << "desk " << d.id;
  }
}

TEST(Tour, SmallSceneViewsEveryDeskWithoutCollision) { check_tour(small_scene()); }

TEST(Tour, OfficeViewsEveryDeskWithoutCollision) { check_tour(shipped("office")); }

// Two rooms joined by a door: the tour passes through it.
TEST(Tour, LabViewsEveryDeskWithoutCollision) { check_tour(shipped("lab")); }

TEST(Tour, IsDeterministic) {
  const Scene s = small_scene();
  const TourPlan a = plan_tour(s), b = plan_tour(s);
  ASSERT_EQ(a.trajectory.samples.size(), b.trajectory.samples.size());
  for (std::size_t i = 0; i < a.trajectory.samples.size(); ++i) {
    ASSERT_EQ(a.trajectory.samples[i].base.x, b.trajectory.samples[i].base.x);
    ASSERT_EQ(a.trajectory.samples[i].pan_rad, b.trajectory.samples[i].pan_rad);
  }
}

TEST(Tour, StartInsideObstacleIsAnError) {
  Scene s = small_scene();
  s.robot_start = {1.5, 1.2, 0};  // under desk 1
  EXPECT_THROW((void)plan_tour(s), Error);
}

TEST(PlanPath, GoesAroundAWallThroughTheGapNearlyOptimally) {
  // Room 6 x 4 with a wall along x = 3 from y = 0 up to y = 3: the way from the west half to the
  // east half passes round the wall's end. Analytic length: two tangents to the inflated end
  // (a disc of radius r = 0.25 + 0.05 about (3, 3)) and the arc between them.
  Scene s;
  s.name = "gap";
  s.walls = {wall(0, 0, 6, 0), wall(6, 0, 6, 4), wall(6, 4, 0, 4), wall(0, 4, 0, 0),
             wall(3, 0, 3, 2.95)};
  s.robot_start = {1, 1, 0};
  s.person_start = {5, 1, 0};
  const NavigationGrid nav = build_navigation_grid(s);
  const Eigen::Vector2d a(1, 1), b(5, 1), c(3, 3);
  const auto path = plan_path(nav, a, b);
  ASSERT_GE(path.size(), 3u);
  double length = 0;
  for (std::size_t k = 1; k < path.size(); ++k) {
    length += (path[k] - path[k - 1]).norm();
    for (double t = 0; t <= 1; t += 0.01)
      ASSERT_TRUE(nav.free_at(path[k - 1] + t * (path[k] - path[k - 1])));
  }
  const double r = 0.3;
  const double d = (a - c).norm();
  const double tangent = std::sqrt(d * d - r * r);
  // Angle between the two tangent points as seen from c.
  const double to_a = std::atan2(a.y() - c.y(), a.x() - c.x());
  const double to_b = std::atan2(b.y() - c.y(), b.x() - c.x());
  const double off = std::acos(r / d);
  const double arc = std::abs(geometry::wrap_angle((to_a + off) - (to_b - off))) * r;
  const double optimum = 2 * tangent + arc;
  EXPECT_GT(length, optimum * 0.97);
  EXPECT_LT(length, optimum * 1.04);
  // Unreachable goal: inside the wall.
  EXPECT_TRUE(plan_path(nav, a, {3.0, 1.0}).empty());
}

TEST(Waypoints, ParseAndDrive) {
  const std::string text =
      "# a short loop\n"
      "- {x: 1.0, y: 1.0}\n"
      "- {x: 3.0, y: 1.0, yaw_deg: 90, pan_deg: 30, tilt_deg: -20, wait_s: 2}\n"
      "- {x: 3.0, y: 2.5}\n";
  const auto w = parse_waypoints(text, "t.yaml");
  ASSERT_EQ(w.size(), 3u);
  EXPECT_EQ(w[1].line, 3);
  EXPECT_NEAR(*w[1].yaw_rad, geometry::kPi / 2, 1e-12);
  const MotionOptions motion;
  const Trajectory t = trajectory_from_waypoints(w, motion);
  // 2 m at 0.3 m/s, a 90 degree turn at 0.8 rad/s, a 2 s wait, 1.5 m: nothing else.
  const double expected = 2.0 / 0.3 + (geometry::kPi / 2) / 0.8 + 2.0 + 1.5 / 0.3;
  EXPECT_NEAR(t.duration_s(), expected, 1e-6);
  EXPECT_NEAR(t.path_length_m(), 3.5, 1e-9);
  EXPECT_LT((t.samples.back().base.position() - Eigen::Vector2d(3.0, 2.5)).norm(), 1e-12);
  // At the end of the wait at waypoint 2 the head has reached its pan and tilt.
  const TrajectorySample s = t.at(2.0 / 0.3 + (geometry::kPi / 2) / 0.8 + 2.0 - 1e-6);
  EXPECT_NEAR(s.base.x, 3.0, 1e-9);
  EXPECT_NEAR(s.pan_rad, geometry::deg_to_rad(30), 1e-9);
  EXPECT_NEAR(s.tilt_rad, geometry::deg_to_rad(-20), 1e-9);
}

void expect_error(const std::function<void()>& f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(Waypoints, ErrorsNameLineAndColumn) {
  expect_error([] { (void)parse_waypoints("- {x: 1, y: 2}\n- {x: 1, z: 2}\n", "t.yaml"); },
               "t.yaml:2:10: unknown key 'z'");
  expect_error([] { (void)parse_waypoints("- {x: 1, y: 2}\n- {x: 1}\n", "t.yaml"); },
               "t.yaml:2:3: waypoint 2: missing y");
  expect_error([] { (void)parse_waypoints("- {x: 1, y: two}\n", "t.yaml"); },
               "t.yaml:1:13: y: expected a number");
  expect_error([] { (void)parse_waypoints("- {x: 1, y: 2, wait_s: -1}\n", "t.yaml"); },
               "t.yaml:1:24: wait_s must be >= 0");
  expect_error([] { (void)parse_waypoints("- {x: 1, y: [2\n", "t.yaml"); }, "t.yaml:");
  expect_error([] { (void)parse_waypoints("x: 1\n", "t.yaml"); }, "t.yaml:1:1: expected a list");
  const Scene s = small_scene();
  // Waypoint 2 lies under desk 1; the leg to waypoint 3 crosses desk 3 at y = 3.9.
  const auto inside = parse_waypoints("- {x: 6, y: 1}\n- {x: 1.5, y: 1.2}\n", "w.yaml");
  expect_error([&] { check_waypoints(s, inside, "w.yaml"); },
               "w.yaml:2:3: waypoint 2 (1.50, 1.20)");
  const auto crossing = parse_waypoints("- {x: 1.5, y: 2.55}\n- {x: 1.5, y: 4.6}\n", "w.yaml");
  expect_error([&] { check_waypoints(s, crossing, "w.yaml"); },
               "w.yaml:2:3: the leg from waypoint 1 to 2");
}

}  // namespace
}  // namespace coseek::sim
