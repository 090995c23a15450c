#pragma once
// Small scenes and log helpers shared by the simulated person's tests.

#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "coseek/core/event_log.hpp"
#include "coseek/sim/person.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"

namespace coseek::sim::testing {

using Json = nlohmann::json;

inline Wall wall(double x0, double y0, double x1, double y1, double height_m = 2.5) {
  Wall w;
  w.from = {x0, y0};
  w.to = {x1, y1};
  w.thickness_m = 0.1;
  w.height_m = height_m;
  return w;
}

inline Desk desk(int id, double x, double y, double yaw_rad = 0.0) {
  Desk d;
  d.id = id;
  d.center = {x, y};
  d.yaw_rad = yaw_rad;
  return d;
}

inline Box box(double x, double y, double sx, double sy, double height_m) {
  Box b;
  b.name = "box";
  b.center = {x, y};
  b.size_m = {sx, sy, height_m};
  return b;
}

// A 10 m x 6 m room.
inline Scene room() {
  Scene s;
  s.name = "room";
  s.walls = {wall(0, 0, 10, 0), wall(10, 0, 10, 6), wall(10, 6, 0, 6), wall(0, 6, 0, 0)};
  s.person_start = {1.0, 3.0, 0.0};
  s.robot_start = {1.0, 1.0, 0.0};
  return s;
}

inline Target apple_on(const Scene& s, int desk_id) {
  Target t;
  t.desk_id = desk_id;
  const Desk* d = s.find_desk(desk_id);
  t.center = {d->center.x(), d->center.y(), d->top_height_m + t.radius_m};
  return t;
}

// The robot far away in a corner, looking at nothing (out of the person's way).
inline RobotAppearance robot_away(const Scene& s) {
  RobotAppearance r;
  r.pose = s.robot_start;
  return r;
}

inline std::vector<Json> events(const EventLog& log, const std::string& type) {
  std::vector<Json> out;
  for (const std::string& line : log.lines()) {
    Json j = Json::parse(line);
    if (j["type"] == type) out.push_back(j);
  }
  return out;
}

inline std::set<int> seen_desks(const EventLog& log) {
  std::set<int> out;
  for (const Json& j : events(log, "person-saw-desk")) out.insert(j["desk"].get<int>());
  return out;
}

// Where the person must never stand: every obstacle of the scene grown by its body radius less a
// cell of its walking raster, on a fine (0.02 m) raster.
struct ObstacleRaster {
  geometry::Grid2 grid;
  std::vector<std::uint8_t> hit;
  [[nodiscard]] bool inside(const Eigen::Vector2d& p) const {
    const auto c = grid.cell_in_grid(p);
    return !c || hit[grid.index(*c)] != 0;
  }
};

inline ObstacleRaster obstacle_raster(const Scene& s, const PersonOptions& o) {
  ObstacleRaster r;
  r.grid = geometry::Grid2::covering(s.min_corner() - Eigen::Vector2d::Constant(1),
                                     s.max_corner() + Eigen::Vector2d::Constant(1), 0.02);
  r.hit = rasterize_obstacles(build_primitives(s, {}), r.grid, 0.02, 1.9,
                              o.body_radius_m - o.nav_resolution_m);
  return r;
}

}  // namespace coseek::sim::testing
