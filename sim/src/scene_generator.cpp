#include "coseek/sim/scene_generator.hpp"

#include <algorithm>
#include <cmath>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/geometry/grid2.hpp"
#include "coseek/sim/primitives.hpp"
#include "scene_generator_stages.hpp"

#include <optional>

namespace coseek::sim {

// ---------------------------------------------------------------------------------------------
// Reachability

std::string ReachabilityReport::message() const {
  if (!start_free) return "robot_start is inside an obstacle inflated by the robot radius";
  std::string m;
  if (!person_reachable) m = "person_start is not reachable from robot_start";
  if (!unreachable_desks.empty()) {
    if (!m.empty()) m += "; ";
    m += unreachable_desks.size() == 1 ? "desk " : "desks ";
    for (std::size_t i = 0; i < unreachable_desks.size(); ++i) {
      m += (i ? ", " : "") + std::to_string(unreachable_desks[i]);
    }
    m += unreachable_desks.size() == 1 ? " has" : " have";
    m += " no viewing spot reachable from robot_start";
  }
  return m.empty() ? "every desk reachable" : m;
}

ReachabilityReport check_desk_reachability(const Scene& scene, const ReachabilityOptions& options) {
  ReachabilityReport report;
  const ScenePrimitives prims = build_primitives(scene, {});
  const double pad = options.view_distance_m + options.robot_radius_m + 1.0;
  const geometry::Grid2 grid = geometry::Grid2::covering(
      scene.min_corner() - Eigen::Vector2d::Constant(pad),
      scene.max_corner() + Eigen::Vector2d::Constant(pad), options.resolution_m);
  const std::vector<std::uint8_t> blocked =
      rasterize_obstacles(prims, grid, options.z_min_m, options.z_max_m, options.robot_radius_m);

  std::vector<std::uint8_t> reached(grid.size(), 0);
  const auto start = grid.cell_in_grid(scene.robot_start.position());
  report.start_free = start && !blocked[grid.index(*start)];
  if (report.start_free) {
    std::vector<std::size_t> stack{grid.index(*start)};
    reached[stack.back()] = 1;
    while (!stack.empty()) {
      const geometry::Cell c = grid.cell_at(stack.back());
      stack.pop_back();
      ++report.reachable_cells;
      const geometry::Cell next[4] = {
          {c.x + 1, c.y}, {c.x - 1, c.y}, {c.x, c.y + 1}, {c.x, c.y - 1}};
      for (const auto& n : next) {
        if (!grid.contains(n)) continue;
        const std::size_t i = grid.index(n);
        if (reached[i] || blocked[i]) continue;
        reached[i] = 1;
        stack.push_back(i);
      }
    }
  }
  report.reachable_area_m2 =
      static_cast<double>(report.reachable_cells) * options.resolution_m * options.resolution_m;
  // Obstacles that hide a desk top from a camera at about the robot's head height.
  const std::vector<std::uint8_t> view_blocked =
      rasterize_obstacles(prims, grid, options.view_blocker_height_m, options.z_max_m + 1e3, 0.0);
  // True when the segment from a to b (stopping one cell short of b) crosses no view blocker.
  auto clear_view = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const double len = (b - a).norm();
    const double step = 0.5 * options.resolution_m;
    for (double t = 0; t < len - options.resolution_m; t += step) {
      const auto cell = grid.cell_in_grid(a + (b - a) * (t / len));
      if (!cell || view_blocked[grid.index(*cell)]) return false;
    }
    return true;
  };
  const auto person = grid.cell_in_grid(scene.person_start.position());
  report.person_reachable = person && reached[grid.index(*person)];

  for (const Desk& d : scene.desks) {
    // Cells within view_distance_m of the top's rectangle (in the desk frame).
    const double c = std::cos(d.yaw_rad), s = std::sin(d.yaw_rad);
    const double hx = 0.5 * d.size_m.x(), hy = 0.5 * d.size_m.y();
    const double reach = options.view_distance_m;
    const double rx = std::abs(c) * hx + std::abs(s) * hy + reach;
    const double ry = std::abs(s) * hx + std::abs(c) * hy + reach;
    const geometry::Cell lo = grid.cell_of(d.center - Eigen::Vector2d(rx, ry));
    const geometry::Cell hi = grid.cell_of(d.center + Eigen::Vector2d(rx, ry));
    bool viewable = false;
    for (int y = std::max(0, lo.y); y <= std::min(grid.height - 1, hi.y) && !viewable; ++y) {
      for (int x = std::max(0, lo.x); x <= std::min(grid.width - 1, hi.x); ++x) {
        const geometry::Cell cell{x, y};
        if (!reached[grid.index(cell)]) continue;
        const Eigen::Vector2d at = grid.center_of(cell);
        const Eigen::Vector2d p = at - d.center;
        const double lx = c * p.x() + s * p.y(), ly = -s * p.x() + c * p.y();
        const double ox = std::max(std::abs(lx) - hx, 0.0);
        const double oy = std::max(std::abs(ly) - hy, 0.0);
        if (ox * ox + oy * oy > reach * reach) continue;
        // The top's point nearest to the cell, back in world coordinates.
        const double nx = std::clamp(lx, -hx, hx), ny = std::clamp(ly, -hy, hy);
        const Eigen::Vector2d nearest =
            d.center + Eigen::Vector2d(c * nx - s * ny, s * nx + c * ny);
        if (clear_view(at, nearest) || clear_view(at, d.center)) {
          viewable = true;
          break;
        }
      }
    }
    if (!viewable) report.unreachable_desks.push_back(d.id);
  }
  return report;
}

// ---------------------------------------------------------------------------------------------
// Generator

namespace {

using coseek::Rng;
using coseek::uniform01;

struct Rect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  [[nodiscard]] double w() const { return x1 - x0; }
  [[nodiscard]] double h() const { return y1 - y0; }
  [[nodiscard]] double area() const { return w() * h(); }
};

// A door opening in a wall: its centre and whether the wall runs along y (x = const).
struct Door {
  Eigen::Vector2d center;
  bool vertical_wall = false;
};

// A desk position: the desk's centre, yaw and the outward direction of its front (chair side).
struct Slot {
  Eigen::Vector2d center;
  double yaw_deg = 0;
  Eigen::Vector2d front;
  int group = 0;
};

// Rounds to a multiple of step (1/step an integer); the result is the double nearest to that
// decimal, so the scene file shows it briefly (7.4, not 7.4000000000000004).
double round_to(double v, double step) {
  const double inv = std::round(1.0 / step);
  return std::round(v * inv) / inv;
}
double r2(double v) { return round_to(v, 0.01); }
double uniform(Rng& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }
int uniform_int(Rng& rng, int lo, int hi) {  // inclusive
  return lo + std::min(hi - lo, static_cast<int>(uniform01(rng) * (hi - lo + 1)));
}

// Doors lying on the boundary of `r`, projected on the axis along the boundary line.
bool near_door_on_boundary(const Rect& r, const std::vector<Door>& doors, bool split_vertical,
                           double at, double clearance) {
  for (const Door& d : doors) {
    if (split_vertical) {
      // A vertical split wall at x = at ends on the room's bottom and top walls (horizontal).
      const bool on_side = !d.vertical_wall && (std::abs(d.center.y() - r.y0) < 1e-6 ||
                                                std::abs(d.center.y() - r.y1) < 1e-6);
      if (on_side && std::abs(d.center.x() - at) < clearance) return true;
    } else {
      const bool on_side = d.vertical_wall && (std::abs(d.center.x() - r.x0) < 1e-6 ||
                                               std::abs(d.center.x() - r.x1) < 1e-6);
      if (on_side && std::abs(d.center.y() - at) < clearance) return true;
    }
  }
  return false;
}

// Desk slots in one room: back-to-back pairs of rows along the room's long axis, in groups of
// `run` desks separated by cross aisles.
std::vector<Slot> room_slots(const Rect& room, double wall_margin, Rng& rng, int& next_group) {
  const Rect in{room.x0 + wall_margin, room.y0 + wall_margin, room.x1 - wall_margin,
                room.y1 - wall_margin};
  std::vector<Slot> slots;
  if (in.w() <= 0 || in.h() <= 0) return slots;
  const bool along_x = in.w() >= in.h();
  const double iu = along_x ? in.w() : in.h(), iv = along_x ? in.h() : in.w();
  const double width = (uniform_int(rng, 0, 2) == 0) ? 1.4 : 1.2;
  const double depth = (uniform_int(rng, 0, 3) == 0) ? 0.8 : 0.7;
  const int run = uniform_int(rng, 2, 4);
  // Between neighbouring desks of a group: wide enough (4 cells at 0.05 m) that the height slice
  // keeps them apart, as in the shipped scenes.
  const double gap = 0.2;
  const double cross_aisle = round_to(uniform(rng, 1.1, 1.5), 0.05);
  const double aisle = round_to(uniform(rng, 1.4, 1.8), 0.05);

  // Along u: groups of up to `run` desks.
  std::vector<std::vector<double>> groups_u;  // desk centres along u, per group
  {
    double u = 0;
    while (u + width <= iu + 1e-9) {
      std::vector<double> g;
      for (int k = 0; k < run && u + width <= iu + 1e-9; ++k) {
        g.push_back(u + width / 2);
        u += width + gap;
      }
      groups_u.push_back(g);
      u += cross_aisle - gap;
    }
  }
  // Along v: pairs of rows (pitch 2 depth + aisle), then a single row if it still fits.
  struct Row {
    double v;
    double front;  // -1 or +1 along v
    int pair;
  };
  std::vector<Row> rows;
  {
    double v = 0;
    int pair = 0;
    while (v + 2 * depth + gap <= iv + 1e-9) {
      rows.push_back({v + depth / 2, -1, pair});
      rows.push_back({v + depth + gap + depth / 2, +1, pair});
      v += 2 * depth + gap + aisle;
      ++pair;
    }
    if (v + depth <= iv + 1e-9) rows.push_back({v + depth / 2, -1, pair});
  }
  if (groups_u.empty() || rows.empty()) return slots;
  // Centre the pattern in the room.
  const double used_u = groups_u.back().back() + width / 2;
  const double used_v = rows.back().v + depth / 2;
  const double off_u = (iu - used_u) / 2, off_v = (iv - used_v) / 2;
  const int pairs = rows.back().pair + 1;
  for (std::size_t gi = 0; gi < groups_u.size(); ++gi) {
    for (int p = 0; p < pairs; ++p) {
      const int group = next_group++;
      for (const Row& row : rows) {
        if (row.pair != p) continue;
        for (double u : groups_u[gi]) {
          Slot s;
          const double cu = off_u + u, cv = off_v + row.v;
          s.center = along_x ? Eigen::Vector2d(in.x0 + cu, in.y0 + cv)
                             : Eigen::Vector2d(in.x0 + cv, in.y0 + cu);
          s.center = Eigen::Vector2d(r2(s.center.x()), r2(s.center.y()));
          s.yaw_deg = along_x ? 0 : 90;
          s.front = along_x ? Eigen::Vector2d(0, row.front) : Eigen::Vector2d(row.front, 0);
          s.group = group;
          slots.push_back(s);
        }
      }
    }
  }
  return slots;
}

// Appends one generated wall from a to b (2.6 m high, light grey).
void add_wall(Scene& scene, double thickness_m, Eigen::Vector2d a, Eigen::Vector2d b) {
  Wall w;
  w.from = a;
  w.to = b;
  w.thickness_m = thickness_m;
  w.height_m = 2.6;
  w.color = Rgb{200, 200, 195};
  scene.walls.push_back(w);
}

// The floor's width and height (m): floor_area_per_desk_m2 a desk (at least 18 m2 a room) grown
// by `scale`, with an aspect ratio drawn in [1.2, 1.6]; both sides on 0.1 m and at least 4 m.
Eigen::Vector2d floor_size(const GeneratorOptions& opt, Rng& rng, double scale) {
  const double area = std::max(opt.desks * opt.floor_area_per_desk_m2, opt.rooms * 18.0) * scale;
  const double aspect = uniform(rng, 1.2, 1.6);
  const double W = std::max(4.0, round_to(std::sqrt(area * aspect), 0.1));
  const double H = std::max(4.0, round_to(area / W, 0.1));
  return {W, H};
}

// Splits the largest room across its longer side with a new wall (at 40-60 % of the side, clear
// of the doors already on the walls it meets) and puts a door in that wall. False when the room
// is too small to split, or no tried line is clear of the doors.
bool split_largest_room(const GeneratorOptions& opt, Rng& rng, std::vector<Rect>& rooms,
                        std::vector<Door>& doors, Scene& scene) {
  const double t = opt.wall_thickness_m, dw = opt.door_width_m;
  const double min_room = 3.2;
  std::size_t big = 0;
  for (std::size_t i = 1; i < rooms.size(); ++i) {
    if (rooms[i].area() > rooms[big].area() + 1e-9) big = i;
  }
  const Rect r = rooms[big];
  const bool vertical = r.w() >= r.h();  // a vertical wall splits a wide room
  const double lo = vertical ? r.x0 : r.y0, hi = vertical ? r.x1 : r.y1;
  if (hi - lo < 2 * min_room) return false;
  std::optional<double> at;
  for (int tries = 0; tries < 12 && !at; ++tries) {
    const double f = uniform(rng, 0.4, 0.6);
    const double s = round_to(lo + f * (hi - lo), 0.1);
    if (s - lo < min_room || hi - s < min_room) continue;
    if (near_door_on_boundary(r, doors, vertical, s, dw / 2 + t + 0.3)) continue;
    at = s;
  }
  if (!at) return false;
  const double s = *at;
  // The door: somewhere along the new wall, clear of its ends.
  const double a0 = vertical ? r.y0 : r.x0, a1 = vertical ? r.y1 : r.x1;
  const double margin = 0.5 + dw / 2 + t;
  if (a1 - a0 < 2 * margin) return false;
  const double c = round_to(uniform(rng, a0 + margin, a1 - margin), 0.1);
  // Wall pieces end half a thickness short of the opening (walls are extended at their ends).
  const double e0 = r2(c - dw / 2 - t / 2), e1 = r2(c + dw / 2 + t / 2);
  if (vertical) {
    add_wall(scene, t, {s, a0}, {s, e0});
    add_wall(scene, t, {s, e1}, {s, a1});
    doors.push_back({{s, c}, true});
    rooms[big] = {r.x0, r.y0, s, r.y1};
    rooms.push_back({s, r.y0, r.x1, r.y1});
  } else {
    add_wall(scene, t, {a0, s}, {e0, s});
    add_wall(scene, t, {e1, s}, {a1, s});
    doors.push_back({{c, s}, false});
    rooms[big] = {r.x0, r.y0, r.x1, s};
    rooms.push_back({r.x0, s, r.x1, r.y1});
  }
  return true;
}

// The floor cut into rooms, with the doors in the walls between them.
struct RoomLayout {
  std::vector<Rect> rooms;  // in reading order (south to north, west to east)
  std::vector<Door> doors;
};

// Rooms: the whole floor, then the largest room split until there are opt.rooms; the inner walls
// go into `scene`. Empty when a split fails.
std::optional<RoomLayout> split_rooms(const GeneratorOptions& opt, Rng& rng,
                                      const Eigen::Vector2d& size_m, Scene& scene) {
  RoomLayout layout;
  layout.rooms = {{0, 0, size_m.x(), size_m.y()}};
  for (int k = 1; k < opt.rooms; ++k) {
    if (!split_largest_room(opt, rng, layout.rooms, layout.doors, scene)) return std::nullopt;
  }
  // Rooms in reading order (south to north, west to east) for stable desk numbering.
  std::sort(layout.rooms.begin(), layout.rooms.end(), [](const Rect& a, const Rect& b) {
    if (a.y0 != b.y0) return a.y0 < b.y0;
    return a.x0 < b.x0;
  });
  return layout;
}

// True when a piece of furniture of length `len`, centred at `along` on side `side` of room `r`
// (0 south, 1 east, 2 north, 3 west), comes within 0.6 m of a door in that side's wall.
bool near_door_on_side(const Rect& r, const std::vector<Door>& doors, int side, double along,
                       double len, double door_width_m) {
  const bool horizontal = side == 0 || side == 2;
  bool blocked = false;
  for (const Door& d : doors) {
    const bool same_line =
        horizontal ? (!d.vertical_wall && std::abs(d.center.y() - (side == 0 ? r.y0 : r.y1)) < 1e-6)
                   : (d.vertical_wall && std::abs(d.center.x() - (side == 3 ? r.x0 : r.x1)) < 1e-6);
    const double d_along = horizontal ? d.center.x() : d.center.y();
    if (same_line && std::abs(d_along - along) < len / 2 + door_width_m / 2 + 0.6) blocked = true;
  }
  return blocked;
}

// Shelves and cabinets: one or two per room against a random wall, clear of doors and of each
// other (by 0.3 m); a piece that does not fit is left out.
void place_wall_furniture(const GeneratorOptions& opt, Rng& rng, const RoomLayout& layout,
                          Scene& scene) {
  const double t = opt.wall_thickness_m, dw = opt.door_width_m;
  std::vector<Rect> furniture;
  for (std::size_t ri = 0; ri < layout.rooms.size(); ++ri) {
    const Rect& r = layout.rooms[ri];
    const int count = uniform_int(rng, 1, 2);
    for (int n = 0; n < count; ++n) {
      const bool shelf = uniform01(rng) < 0.6;
      const double len = shelf ? round_to(uniform(rng, 1.2, 2.0), 0.1) : 0.9;
      const double dep = shelf ? 0.4 : 0.5;
      const double hgt = shelf ? 1.8 : 1.1;
      const int side = uniform_int(rng, 0, 3);  // 0 south, 1 east, 2 north, 3 west
      const bool horizontal = side == 0 || side == 2;
      const double a0 = (horizontal ? r.x0 : r.y0) + t / 2 + 0.05;
      const double a1 = (horizontal ? r.x1 : r.y1) - t / 2 - 0.05;
      if (a1 - a0 < len) continue;
      const double along = r2(uniform(rng, a0 + len / 2, a1 - len / 2));
      const double off = t / 2 + dep / 2 + 0.01;
      Eigen::Vector2d center = Eigen::Vector2d::Zero();
      if (side == 0) center = {along, r.y0 + off};
      if (side == 2) center = {along, r.y1 - off};
      if (side == 1) center = {r.x1 - off, along};
      if (side == 3) center = {r.x0 + off, along};
      center = Eigen::Vector2d(r2(center.x()), r2(center.y()));
      bool blocked = near_door_on_side(r, layout.doors, side, along, len, dw);
      const double hx = (horizontal ? len : dep) / 2, hy = (horizontal ? dep : len) / 2;
      const Rect fr{center.x() - hx, center.y() - hy, center.x() + hx, center.y() + hy};
      for (const Rect& o : furniture) {
        if (fr.x0 < o.x1 + 0.3 && o.x0 < fr.x1 + 0.3 && fr.y0 < o.y1 + 0.3 && o.y0 < fr.y1 + 0.3) {
          blocked = true;
        }
      }
      if (blocked) continue;
      furniture.push_back(fr);
      Box b;
      b.kind = shelf ? "shelf" : "cabinet";
      b.name = b.kind + "_" + std::to_string(scene.boxes.size() + 1);
      b.center = center;
      b.size_m = Eigen::Vector3d(len, dep, hgt);
      b.yaw_rad = horizontal ? 0.0 : geometry::deg_to_rad(90);
      b.color = shelf ? Rgb{140, 105, 60} : Rgb{110, 115, 125};
      scene.boxes.push_back(b);
    }
  }
}

// `count` of a room's slots, whole groups first in a random group order (so desks stay in
// clusters), returned in group order.
std::vector<Slot> choose_slots(const std::vector<Slot>& slots, std::size_t count, Rng& rng) {
  std::vector<int> groups;
  for (const Slot& s : slots) {
    if (groups.empty() || groups.back() != s.group) groups.push_back(s.group);
  }
  for (std::size_t g = 0; g + 1 < groups.size(); ++g) {
    const std::size_t j =
        g + static_cast<std::size_t>(uniform_int(rng, 0, static_cast<int>(groups.size() - g - 1)));
    std::swap(groups[g], groups[j]);
  }
  std::vector<Slot> chosen;
  for (int g : groups) {
    for (const Slot& s : slots) {
      if (s.group == g && chosen.size() < count) chosen.push_back(s);
    }
  }
  std::stable_sort(chosen.begin(), chosen.end(),
                   [](const Slot& a, const Slot& b) { return a.group < b.group; });
  return chosen;
}

// A desk on each chosen slot (one colour per room, ids in order), each with a chair on its front
// side with probability opt.chair_probability.
void add_desks(const GeneratorOptions& opt, Rng& rng, const std::vector<Slot>& chosen,
               Scene& scene) {
  const Rgb desk_colors[3] = {{150, 110, 70}, {165, 125, 85}, {135, 100, 65}};
  const Rgb color = desk_colors[uniform_int(rng, 0, 2)];
  for (const Slot& s : chosen) {
    Desk d;
    d.id = static_cast<int>(scene.desks.size()) + 1;
    d.center = s.center;
    d.yaw_rad = geometry::deg_to_rad(s.yaw_deg);
    d.color = color;
    scene.desks.push_back(d);
    if (uniform01(rng) < opt.chair_probability) {
      const double half_depth = d.size_m.y() / 2;
      Chair c;
      c.center = s.center + s.front * (half_depth + 0.15);
      c.center = Eigen::Vector2d(r2(c.center.x()), r2(c.center.y()));
      // The sitter faces the desk.
      c.yaw_rad = geometry::deg_to_rad(
          std::round(geometry::rad_to_deg(std::atan2(-s.front.y(), -s.front.x()))));
      scene.chairs.push_back(c);
    }
  }
}

// Desk slots per room, then the requested number of desks spread by capacity. False when the
// rooms hold fewer slots than opt.desks.
bool place_desks(const GeneratorOptions& opt, Rng& rng, const std::vector<Rect>& rooms,
                 Scene& scene) {
  const double wall_margin = opt.wall_thickness_m / 2 + 1.3;
  int next_group = 0;
  std::vector<std::vector<Slot>> slots(rooms.size());
  std::vector<std::size_t> room_capacity(rooms.size());
  std::size_t capacity = 0;
  for (std::size_t i = 0; i < rooms.size(); ++i) {
    slots[i] = room_slots(rooms[i], wall_margin, rng, next_group);
    room_capacity[i] = slots[i].size();
    capacity += slots[i].size();
  }
  const std::size_t wanted = static_cast<std::size_t>(opt.desks);
  if (capacity < wanted) return false;
  const std::vector<std::size_t> per_room = detail::desks_per_room(room_capacity, wanted);
  for (std::size_t i = 0; i < rooms.size(); ++i) {
    add_desks(opt, rng, choose_slots(slots[i], per_room[i], rng), scene);
  }
  return true;
}

// Start poses: random free spots (clear of everything by 0.45 m) on a size_m floor, the person
// 0.8-2.5 m from the robot, headings in 45 degree steps. False when no such spots exist.
bool place_start_poses(Rng& rng, const Eigen::Vector2d& size_m, Scene& scene) {
  const double W = size_m.x(), H = size_m.y();
  const ScenePrimitives prims = build_primitives(scene, {});
  const geometry::Grid2 grid = geometry::Grid2::covering({0, 0}, {W, H}, 0.1);
  const std::vector<std::uint8_t> blocked = rasterize_obstacles(prims, grid, 0.02, 1.9, 0.45);
  std::vector<std::size_t> free_cells;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const Eigen::Vector2d p = grid.center_of(grid.cell_at(i));
    if (!blocked[i] && p.x() > 0.5 && p.y() > 0.5 && p.x() < W - 0.5 && p.y() < H - 0.5) {
      free_cells.push_back(i);
    }
  }
  if (free_cells.empty()) return false;
  auto pick = [&](const std::vector<std::size_t>& cells) {
    const std::size_t k =
        std::min(cells.size() - 1,
                 static_cast<std::size_t>(uniform01(rng) * static_cast<double>(cells.size())));
    const Eigen::Vector2d p = grid.center_of(grid.cell_at(cells[k]));
    return Eigen::Vector2d(r2(p.x()), r2(p.y()));
  };
  const Eigen::Vector2d robot = pick(free_cells);
  std::vector<std::size_t> near;
  for (std::size_t i : free_cells) {
    const double dist = (grid.center_of(grid.cell_at(i)) - robot).norm();
    if (dist >= 0.8 && dist <= 2.5) near.push_back(i);
  }
  if (near.empty()) return false;
  const Eigen::Vector2d person = pick(near);
  scene.robot_start = {robot.x(), robot.y(), geometry::deg_to_rad(uniform_int(rng, -3, 4) * 45.0)};
  scene.person_start = {person.x(), person.y(),
                        geometry::deg_to_rad(uniform_int(rng, -3, 4) * 45.0)};
  return true;
}

// One layout attempt: outer walls, rooms, wall furniture, desks and chairs, start poses. Empty
// when a stage finds no room for what it must place.
std::optional<Scene> try_layout(const GeneratorOptions& opt, Rng& rng, double scale) {
  const Eigen::Vector2d size_m = floor_size(opt, rng, scale);
  const double t = opt.wall_thickness_m, W = size_m.x(), H = size_m.y();
  Scene scene;
  add_wall(scene, t, {0, 0}, {W, 0});
  add_wall(scene, t, {W, 0}, {W, H});
  add_wall(scene, t, {W, H}, {0, H});
  add_wall(scene, t, {0, H}, {0, 0});
  const std::optional<RoomLayout> layout = split_rooms(opt, rng, size_m, scene);
  if (!layout) return std::nullopt;
  place_wall_furniture(opt, rng, *layout, scene);
  if (!place_desks(opt, rng, layout->rooms, scene)) return std::nullopt;
  if (!place_start_poses(rng, size_m, scene)) return std::nullopt;
  scene.targets.count = std::min(3, opt.desks);
  return scene;
}

}  // namespace

namespace detail {

// Desks over rooms by the largest-remainder rule (scene_generator_stages.hpp).
std::vector<std::size_t> desks_per_room(const std::vector<std::size_t>& room_capacity,
                                        std::size_t wanted) {
  std::size_t capacity = 0;
  for (std::size_t c : room_capacity) capacity += c;
  std::vector<std::size_t> per_room(room_capacity.size(), 0);
  std::size_t given = 0;
  std::vector<std::pair<double, std::size_t>> frac;
  for (std::size_t i = 0; i < room_capacity.size(); ++i) {
    const double share = static_cast<double>(wanted) * static_cast<double>(room_capacity[i]) /
                         static_cast<double>(capacity);
    per_room[i] = static_cast<std::size_t>(std::floor(share));
    given += per_room[i];
    frac.emplace_back(-(share - std::floor(share)), i);
  }
  std::sort(frac.begin(), frac.end());
  for (std::size_t k = 0; given < wanted; k = (k + 1) % frac.size()) {
    const std::size_t i = frac[k].second;
    if (per_room[i] < room_capacity[i]) {
      ++per_room[i];
      ++given;
    }
  }
  return per_room;
}

}  // namespace detail

Scene generate_scene(const GeneratorOptions& options) {
  if (options.desks < 1) throw Error("scene generator: --desks must be at least 1");
  if (options.rooms < 1) throw Error("scene generator: --rooms must be at least 1");
  if (options.door_width_m < 2 * options.reachability.robot_radius_m + 0.1) {
    throw Error("scene generator: door_width_m is too narrow for the robot");
  }
  const std::string name = options.name.empty() ? "generated_s" + std::to_string(options.seed) +
                                                      "_d" + std::to_string(options.desks) + "_r" +
                                                      std::to_string(options.rooms)
                                                : options.name;
  std::string last_problem = "no layout had room for the desks";
  for (int attempt = 0; attempt < options.max_attempts; ++attempt) {
    Rng rng(
        coseek::derive_seed(options.seed, "scene-generator", static_cast<std::uint64_t>(attempt)));
    // Every few failed attempts the floor grows by 10 %.
    double scale = 1.0;  // by multiplication, not pow(): the same bits with every libm
    for (int k = 0; k < attempt / 3; ++k) scale *= 1.1;
    std::optional<Scene> scene = try_layout(options, rng, scale);
    if (!scene) continue;
    scene->name = name;
    scene->description = "Generated layout: seed " + std::to_string(options.seed) + ", " +
                         std::to_string(options.desks) + " desks in " +
                         std::to_string(options.rooms) + (options.rooms == 1 ? " room" : " rooms");
    // Checked, not assumed: the scene must read back valid and pass the reachability check.
    try {
      (void)parse_scene(scene_to_yaml(*scene), name);
    } catch (const Error& e) {
      last_problem = e.what();
      continue;
    }
    const ReachabilityReport report = check_desk_reachability(*scene, options.reachability);
    if (!report.ok()) {
      last_problem = report.message();
      continue;
    }
    return *scene;
  }
  throw Error("scene generator: no valid layout for " + std::to_string(options.desks) +
              " desks in " + std::to_string(options.rooms) + " rooms after " +
              std::to_string(options.max_attempts) + " attempts (last problem: " + last_problem +
              ")");
}

}  // namespace coseek::sim
