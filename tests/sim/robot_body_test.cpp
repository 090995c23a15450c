// The robot's body (docs/robot_agent.md, "Body") in the simulator: two rooms joined by a 1.4 m
// door with a board hanging across the door at 1.10-1.15 m (a sign the laser at 0.3 m never
// sees). The HSR-like 1.0 m body passes under it once the camera has mapped it (the obstacle band
// of before, to 1.5 m, made the board an obstacle) and explores the far room, its disc never
// touching the scene below its top. Ground truth: the scene's geometry.

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include "coseek/core/event_log.hpp"

#include <octomap/OcTree.h>

#include "coseek/core/random.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/robot/robot_agent.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensors.hpp"
#include "coseek/sim/tour.hpp"

namespace coseek::sim {
namespace {

Wall wall(double x0, double y0, double x1, double y1) {
  Wall w;
  w.from = {x0, y0};
  w.to = {x1, y1};
  return w;
}

Scene rooms_with_board() {
  Scene s;
  s.name = "rooms_board";
  s.walls = {wall(0, 0, 9, 0), wall(9, 0, 9, 5), wall(9, 5, 0, 5), wall(0, 5, 0, 0),
             wall(4.5, 0, 4.5, 3.6)};
  Desk d;
  d.id = 1;
  d.center = {2.6, 1.2};
  s.desks.push_back(d);
  d.id = 2;
  d.center = {6.9, 2.4};
  s.desks.push_back(d);
  Box board;
  board.name = "sign";
  board.center = {4.5, 4.3};
  board.size_m = {0.3, 1.4, 0.05};
  board.base_z_m = 1.1;
  s.boxes.push_back(board);
  s.targets.count = 0;
  s.robot_start = {1.0, 4.0, 0.0};
  s.person_start = {8.5, 0.5, 0.0};
  return s;
}

class RenderSensors final : public robot::RobotSensors {
 public:
  RenderSensors(const Scene& scene, std::uint64_t seed)
      : renderer_(build_primitives(scene, place_targets(scene, seed))),
        rng_(coseek::derive_seed(seed, "sensors")) {}
  mapping::LaserScan scan(const geometry::Pose2& base, double time_s) override {
    return renderer_.scan(base, time_s, rng_);
  }
  const perception::RgbdFrame& rgbd(const geometry::Pose2& base, double pan_rad, double tilt_rad,
                                    double time_s) override {
    renderer_.render_rgbd(camera_pose(base, pan_rad, tilt_rad, HeadOptions{}), time_s, rng_,
                          frame_);
    return frame_;
  }

 private:
  Renderer renderer_;
  coseek::Rng rng_;
  perception::RgbdFrame frame_;
};

struct Outcome {
  double max_x_m = 0.0;            // how far into the far room the robot got
  std::size_t collisions = 0;      // poses where the body touched the scene
  bool board_mapped = false;       // an occupied voxel of the board in the robot's map
  std::size_t desks_detected = 0;  // by the robot
};

Outcome drive(double body_height_m) {
  const Scene scene = rooms_with_board();
  const std::uint64_t seed = 5;
  RenderSensors sensors(scene, seed);
  EventLog log;
  robot::RobotOptions o;
  o.body_height_m = body_height_m;
  robot::RobotAgent robot(scene.robot_start, robot::Condition::kNone, o,
                          coseek::derive_seed(seed, "robot"), &log);
  // The true floor for the body: obstacles from the floor to its top, grown by 0.2 m.
  NavigationOptions nav;
  nav.robot_radius_m = 0.2;
  nav.z_max_m = body_height_m;
  const NavigationGrid truth = build_navigation_grid(scene, nav);
  Outcome out;
  for (int k = 0; k < 2400; ++k) {
    robot.step(0.1 * k, 0.1, sensors);
    const Eigen::Vector2d p = robot.pose().position();
    out.max_x_m = std::max(out.max_x_m, p.x());
    if (!truth.free_at(p)) ++out.collisions;
  }
  const octomap::OcTree& tree = robot.voxel_map().tree();
  for (double y = 3.7; y < 4.9; y += 0.05) {
    const octomap::OcTreeNode* n = tree.search(4.5, y, 1.125);
    out.board_mapped = out.board_mapped || (n != nullptr && tree.isNodeOccupied(n));
  }
  out.desks_detected = robot.desks().size();
  return out;
}

TEST(RobotBody, PassesUnderABoardAboveItsTop) {
  const Outcome hsr = drive(1.0);
  EXPECT_TRUE(hsr.board_mapped);
  EXPECT_EQ(hsr.collisions, 0u);
  EXPECT_GT(hsr.max_x_m, 4.8) << "the 1.0 m body stayed in the first room";
  EXPECT_EQ(hsr.desks_detected, 2u);
}

}  // namespace
}  // namespace coseek::sim
