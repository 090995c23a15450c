#pragma once
// Robot trajectories for recording sequences: an automatic tour that views every desk, or a
// trajectory read from a YAML waypoint file (format in docs/datasets.md, "Trajectory files").
// World frame: metres, yaw counter-clockwise from +x; head pan left positive, tilt up positive
// (as sim::camera_pose takes them).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/grid2.hpp"
#include "coseek/geometry/pose.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensors.hpp"

namespace coseek::sim {

struct TrajectorySample {
  double time_s = 0.0;
  geometry::Pose2 base;  // robot base in the world
  double pan_rad = 0.0;
  double tilt_rad = 0.0;
  int desk_id = 0;  // the desk the head points at, 0 while looking ahead
};

// Samples ordered by time; at() interpolates between them (angles along the shorter arc).
struct Trajectory {
  std::vector<TrajectorySample> samples;

  [[nodiscard]] bool empty() const { return samples.empty(); }
  [[nodiscard]] double start_s() const { return samples.empty() ? 0.0 : samples.front().time_s; }
  [[nodiscard]] double end_s() const { return samples.empty() ? 0.0 : samples.back().time_s; }
  [[nodiscard]] double duration_s() const { return end_s() - start_s(); }
  // The state at time t (clamped to [start_s, end_s]); desk_id of the nearer sample.
  [[nodiscard]] TrajectorySample at(double t) const;
  // Length of the base's path (m).
  [[nodiscard]] double path_length_m() const;
};

// How the robot moves along a polyline: turn in place at the turn rate, then drive straight.
struct MotionOptions {
  double speed_mps = 0.3;
  double turn_rate_rad_s = 0.8;
  double head_rate_rad_s = 1.5;   // pan and tilt speed limit
  double sample_dt_s = 0.05;      // spacing of trajectory samples
  double drive_tilt_rad = -0.35;  // looking ahead while driving: floor and desk legs in view
};

// The obstacle raster the robot plans on: primitives reaching into [z_min_m, z_max_m], inflated
// by the robot radius (sim::rasterize_obstacles).
struct NavigationOptions {
  double resolution_m = 0.05;
  double robot_radius_m = 0.25;
  double z_min_m = 0.02;
  double z_max_m = 1.9;
};

struct NavigationGrid {
  geometry::Grid2 grid;
  std::vector<std::uint8_t> blocked;    // inflated obstacles
  std::vector<std::uint8_t> reachable;  // free cells connected to robot_start (8-connected)

  [[nodiscard]] bool free_at(const Eigen::Vector2d& p) const;
  [[nodiscard]] bool reachable_at(const Eigen::Vector2d& p) const;
  // True when the straight segment a-b stays on free cells (checked every resolution / 8).
  [[nodiscard]] bool segment_free(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;
};

// Throws coseek::Error when robot_start lies inside an inflated obstacle.
[[nodiscard]] NavigationGrid build_navigation_grid(const Scene& scene,
                                                   const NavigationOptions& options = {});

// Shortest 8-connected path on the free raster (no corner cutting past blocked cells) from a to
// b, shortened by line-of-sight string pulling; empty when b is unreachable from a.
[[nodiscard]] std::vector<Eigen::Vector2d> plan_path(const NavigationGrid& nav,
                                                     const Eigen::Vector2d& a,
                                                     const Eigen::Vector2d& b);

struct TourOptions {
  NavigationOptions navigation;
  MotionOptions motion;
  HeadOptions head;
  // A viewpoint lies this far from the desk top's edge, preferring `preferred`.
  double min_view_distance_m = 0.8;
  double max_view_distance_m = 1.5;
  double preferred_view_distance_m = 1.0;
  double dwell_s = 2.0;       // standing still at each viewpoint, facing the desk
  double look_ahead_m = 1.5;  // within this path distance of a viewpoint, the head turns to it
  double desk_look_height_m = 0.0;  // aim this far above the top's centre
};

struct Viewpoint {
  int desk_id = 0;
  geometry::Pose2 base;  // facing the desk's centre
  double pan_rad = 0.0;
  double tilt_rad = 0.0;
  double distance_to_edge_m = 0.0;
};

struct TourPlan {
  std::vector<Viewpoint> viewpoints;                // in visiting order
  std::vector<std::vector<Eigen::Vector2d>> paths;  // paths[i] leads to viewpoints[i]
  std::vector<int> unviewable_desks;                // no free, reachable, unobstructed viewpoint
  Trajectory trajectory;
};

// Views every desk: a viewpoint per desk (collision-free, reachable from robot_start, with a clear
// line of sight to the top's centre), visited nearest-next by path length from robot_start, with
// grid shortest paths between them.
[[nodiscard]] TourPlan plan_tour(const Scene& scene, const TourOptions& options = {});

// One waypoint of a trajectory file, with the place it was written (for error messages).
struct Waypoint {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  std::optional<double> yaw_rad;   // heading on arrival (default: the driving direction)
  std::optional<double> pan_rad;   // head on arrival (default 0)
  std::optional<double> tilt_rad;  // default MotionOptions::drive_tilt_rad
  double wait_s = 0.0;
  int line = 0;
  int column = 0;
};

// Reads a waypoint file: a YAML list of {x, y, yaw_deg?, pan_deg?, tilt_deg?, wait_s?}.
// Throws coseek::Error "FILE:LINE:COLUMN: problem" for a syntax error, an unknown key, a missing
// x or y, a non-number or a negative wait.
[[nodiscard]] std::vector<Waypoint> load_waypoints(const std::filesystem::path& path);
[[nodiscard]] std::vector<Waypoint> parse_waypoints(const std::string& yaml_text,
                                                    const std::string& name_for_errors);
// Checks every waypoint and every straight leg against the inflated obstacles of `scene`;
// throws "FILE:LINE:COLUMN: waypoint N ..." for the first one that collides.
void check_waypoints(const Scene& scene, const std::vector<Waypoint>& waypoints,
                     const std::string& name_for_errors, const NavigationOptions& options = {});
// Drives through the waypoints in straight legs (turn, drive, turn to yaw, set head, wait).
[[nodiscard]] Trajectory trajectory_from_waypoints(const std::vector<Waypoint>& waypoints,
                                                   const MotionOptions& motion = {},
                                                   const HeadOptions& head = {});

}  // namespace coseek::sim
