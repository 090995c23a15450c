// Scene files: YAML reading with FILE:LINE:COLUMN errors, validation, writing, shipped scenes and
// target placement. The format is documented in docs/scenes.md.

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/geometry/grid2.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"

namespace coseek::sim {
namespace fs = std::filesystem;
using geometry::deg_to_rad;
using geometry::rad_to_deg;

namespace {

// Clearance radii for the start poses (m): the robot's base and the simulated person's body.
constexpr double kRobotRadiusM = 0.25;
constexpr double kPersonRadiusM = 0.25;
// Overlaps shallower than this (m) count as touching, which is allowed.
constexpr double kTouchEpsM = 1e-6;

// ---------------------------------------------------------------------------------------------
// Reading helpers: every failure names the file, the 1-based line and column, and the problem.

struct Where {
  int line = 0;    // 1-based; 0 when unknown
  int column = 0;  // 1-based
};

Where where(const YAML::Mark& m) {
  if (m.is_null() || m.line < 0) return {};
  return {m.line + 1, m.column + 1};
}

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const Where& w, const std::string& message) const {
    if (w.line <= 0) throw Error::in_file(file_, message);
    throw Error::at(file_, w.line, w.column, message);
  }
  [[noreturn]] void fail(const YAML::Node& node, const std::string& message) const {
    fail(where(node.Mark()), message);
  }

  [[nodiscard]] double number(const YAML::Node& node, const std::string& what) const {
    if (!node.IsScalar()) fail(node, what + " must be a number");
    double v = 0.0;
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      fail(node, what + " must be a number, not '" + node.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(node, what + " must be a finite number");
    return v;
  }
  [[nodiscard]] double positive(const YAML::Node& node, const std::string& what) const {
    const double v = number(node, what);
    if (v <= 0.0) fail(node, what + " must be positive (got " + node.Scalar() + ")");
    return v;
  }
  [[nodiscard]] double non_negative(const YAML::Node& node, const std::string& what) const {
    const double v = number(node, what);
    if (v < 0.0) fail(node, what + " must not be negative (got " + node.Scalar() + ")");
    return v;
  }
  [[nodiscard]] int integer(const YAML::Node& node, const std::string& what) const {
    if (!node.IsScalar()) fail(node, what + " must be an integer");
    try {
      return node.as<int>();
    } catch (const YAML::Exception&) {
      fail(node, what + " must be an integer, not '" + node.Scalar() + "'");
    }
  }
  [[nodiscard]] std::string string(const YAML::Node& node, const std::string& what) const {
    if (!node.IsScalar()) fail(node, what + " must be a string");
    return node.Scalar();
  }
  [[nodiscard]] YAML::Node sequence(const YAML::Node& node, const std::string& what) const {
    if (!node.IsSequence()) fail(node, what + " must be a list");
    return node;
  }
  [[nodiscard]] Eigen::VectorXd numbers(const YAML::Node& node, std::size_t n,
                                        const std::string& what) const {
    const std::string shape = what + " must be a list of " + std::to_string(n) + " numbers";
    if (!node.IsSequence() || node.size() != n)
      fail(node, shape + " [" + std::string(n == 2 ? "x, y" : "x, y, h") + "]");
    Eigen::VectorXd v(static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i) v(static_cast<Eigen::Index>(i)) = number(node[i], what);
    return v;
  }
  [[nodiscard]] Eigen::Vector2d vec2(const YAML::Node& node, const std::string& what) const {
    return numbers(node, 2, what);
  }
  [[nodiscard]] Eigen::Vector2d positive_vec2(const YAML::Node& node,
                                              const std::string& what) const {
    const Eigen::Vector2d v = vec2(node, what);
    for (std::size_t i = 0; i < 2; ++i) {
      if (v(static_cast<Eigen::Index>(i)) <= 0.0) {
        fail(node[i], what + " must be positive (got " + node[i].Scalar() + ")");
      }
    }
    return v;
  }
  [[nodiscard]] Eigen::Vector3d positive_vec3(const YAML::Node& node,
                                              const std::string& what) const {
    const Eigen::Vector3d v = numbers(node, 3, what);
    for (std::size_t i = 0; i < 3; ++i) {
      if (v(static_cast<Eigen::Index>(i)) <= 0.0) {
        fail(node[i], what + " must be positive (got " + node[i].Scalar() + ")");
      }
    }
    return v;
  }
  [[nodiscard]] Rgb color(const YAML::Node& node, const std::string& what) const {
    if (!node.IsSequence() || node.size() != 3) {
      fail(node, what + " must be a list of 3 integers 0-255 [r, g, b]");
    }
    Rgb c{};
    for (std::size_t i = 0; i < 3; ++i) {
      const int v = integer(node[i], what);
      if (v < 0 || v > 255) fail(node[i], what + " components must be in 0-255");
      c[i] = static_cast<std::uint8_t>(v);
    }
    return c;
  }

  [[nodiscard]] const std::string& file() const { return file_; }

 private:
  std::string file_;
};

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

// One YAML mapping with a fixed set of allowed keys: rejects unknown keys (suggesting the closest
// known one) and repeated keys, and reports missing required keys at the mapping itself.
class MapView {
 public:
  MapView(const Reader& reader, const YAML::Node& node, std::string what,
          std::vector<std::string> known)
      : reader_(reader), node_(node), what_(std::move(what)), known_(std::move(known)) {
    if (!node.IsMap()) reader.fail(node, what_ + " must be a mapping of keys to values");
    for (auto it = node.begin(); it != node.end(); ++it) {
      // Copies: yaml-cpp's iterator hands out a temporary proxy.
      const YAML::Node key = it->first;
      const YAML::Node value = it->second;
      if (!key.IsScalar()) reader.fail(key, "keys of " + what_ + " must be plain words");
      const std::string k = key.Scalar();
      if (std::find(known_.begin(), known_.end(), k) == known_.end()) {
        std::string best;
        std::size_t best_d = std::numeric_limits<std::size_t>::max();
        for (const std::string& candidate : known_) {
          const std::size_t d = edit_distance(k, candidate);
          if (d < best_d) {
            best_d = d;
            best = candidate;
          }
        }
        reader.fail(key, "unknown key '" + k + "' in " + what_ + " (did you mean '" + best + "'?)");
      }
      if (values_.count(k) != 0) {
        reader.fail(key, "duplicate key '" + k + "' in " + what_ + " (first at line " +
                             std::to_string(where(keys_.at(k).Mark()).line) + ")");
      }
      keys_.emplace(k, key);
      values_.emplace(k, value);
    }
  }

  [[nodiscard]] bool has(const std::string& key) const { return values_.count(key) != 0; }
  [[nodiscard]] YAML::Node get(const std::string& key) const { return values_.at(key); }
  [[nodiscard]] YAML::Node require(const std::string& key) const {
    if (!has(key)) reader_.fail(node_, what_ + " is missing required key '" + key + "'");
    return get(key);
  }
  [[nodiscard]] const YAML::Node& node() const { return node_; }

 private:
  const Reader& reader_;
  YAML::Node node_;
  std::string what_;
  std::vector<std::string> known_;
  std::map<std::string, YAML::Node> keys_;
  std::map<std::string, YAML::Node> values_;
};

Rgb default_box_color(const std::string& kind) {
  if (kind == "shelf") return {140, 105, 60};
  if (kind == "cabinet") return {110, 115, 125};
  if (kind == "partition") return {95, 125, 150};
  return Box{}.color;
}

// Where each element came from in the file, for geometric error messages.
struct Marks {
  std::vector<Where> walls, desks, desk_ids, boxes, fixed;
  Where walls_key, desks_key, targets, count, robot_start, person_start;
};

// ---------------------------------------------------------------------------------------------
// Geometry for validation: footprints are the oriented rectangles of the scene's primitives.

struct Footprint {
  Eigen::Vector2d center;
  Eigen::Vector2d half;
  double yaw = 0.0;
  double z_min = 0.0, z_max = 0.0;
};

Footprint footprint_of(const BoxPrimitive& b) {
  return {b.center.head<2>(), b.half_extents.head<2>(), b.yaw_rad, b.z_min(), b.z_max()};
}

std::array<Eigen::Vector2d, 4> corners_of(const Footprint& f) {
  const double c = std::cos(f.yaw), s = std::sin(f.yaw);
  const Eigen::Vector2d ax(c * f.half.x(), s * f.half.x()), ay(-s * f.half.y(), c * f.half.y());
  return {f.center - ax - ay, f.center + ax - ay, f.center + ax + ay, f.center - ax + ay};
}

// Separating-axis test: true when the two rectangles overlap by more than kTouchEpsM.
bool footprints_overlap(const Footprint& a, const Footprint& b) {
  const auto ca = corners_of(a), cb = corners_of(b);
  const double yaws[4] = {a.yaw, a.yaw + geometry::kPi / 2, b.yaw, b.yaw + geometry::kPi / 2};
  for (double yaw : yaws) {
    const Eigen::Vector2d axis(std::cos(yaw), std::sin(yaw));
    double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
    for (const auto& p : ca) {
      amin = std::min(amin, p.dot(axis));
      amax = std::max(amax, p.dot(axis));
    }
    for (const auto& p : cb) {
      bmin = std::min(bmin, p.dot(axis));
      bmax = std::max(bmax, p.dot(axis));
    }
    if (std::min(amax, bmax) - std::max(amin, bmin) <= kTouchEpsM) return false;
  }
  return true;
}

bool heights_overlap(const Footprint& a, const Footprint& b) {
  return std::min(a.z_max, b.z_max) - std::max(a.z_min, b.z_min) > kTouchEpsM;
}

// Distance (m) from p to the rectangle (0 inside).
double distance_to(const Footprint& f, const Eigen::Vector2d& p) {
  const Eigen::Vector2d d = p - f.center;
  const double c = std::cos(f.yaw), s = std::sin(f.yaw);
  const double lx = std::max(std::abs(c * d.x() + s * d.y()) - f.half.x(), 0.0);
  const double ly = std::max(std::abs(-s * d.x() + c * d.y()) - f.half.y(), 0.0);
  return std::hypot(lx, ly);
}

std::string fmt_m(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

std::string describe(const Scene& scene, Label label) {
  const int i = label_index(label);
  switch (label_kind(label)) {
    case ElementKind::kWall:
      return "wall " + std::to_string(i + 1);
    case ElementKind::kDeskTop:
    case ElementKind::kDeskLeg:
      return "desk " + std::to_string(i);
    case ElementKind::kBox:
      return "box '" + scene.boxes[static_cast<std::size_t>(i)].name + "'";
    case ElementKind::kChair:
      return "chair " + std::to_string(i + 1);
    default:
      return "an obstacle";
  }
}

std::string line_ref(const Where& w) {
  return w.line > 0 ? " (line " + std::to_string(w.line) + ")" : "";
}

void validate_geometry(const Scene& scene, const Marks& marks, const Reader& reader) {
  const ScenePrimitives prims = build_primitives(scene, {});
  std::vector<Footprint> walls, desk_tops, boxes;
  std::vector<const BoxPrimitive*> obstacles;
  for (const BoxPrimitive& b : prims.boxes) {
    const ElementKind kind = label_kind(b.label);
    if (kind == ElementKind::kFloor) continue;
    obstacles.push_back(&b);
    if (kind == ElementKind::kWall) walls.push_back(footprint_of(b));
    if (kind == ElementKind::kBox) boxes.push_back(footprint_of(b));
    if (kind == ElementKind::kDeskTop) {
      Footprint f = footprint_of(b);
      f.z_min = 0.0;  // the desk occupies everything from the floor up to its top
      desk_tops.push_back(f);
    }
  }
  // walls and desk tops are in scene order (build_primitives emits them so).
  for (std::size_t i = 0; i < scene.desks.size(); ++i) {
    const Desk& d = scene.desks[i];
    for (std::size_t w = 0; w < walls.size(); ++w) {
      if (footprints_overlap(desk_tops[i], walls[w])) {
        reader.fail(marks.desks[i], "desk " + std::to_string(d.id) + " intersects wall " +
                                        std::to_string(w + 1) + line_ref(marks.walls[w]));
      }
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (footprints_overlap(desk_tops[i], desk_tops[j])) {
        reader.fail(marks.desks[i], "desk " + std::to_string(d.id) + " overlaps desk " +
                                        std::to_string(scene.desks[j].id) +
                                        line_ref(marks.desks[j]));
      }
    }
    for (std::size_t b = 0; b < boxes.size(); ++b) {
      if (heights_overlap(desk_tops[i], boxes[b]) && footprints_overlap(desk_tops[i], boxes[b])) {
        reader.fail(marks.desks[i], "desk " + std::to_string(d.id) + " overlaps box '" +
                                        scene.boxes[b].name + "'" + line_ref(marks.boxes[b]));
      }
    }
  }

  // Start poses: clear of every obstacle and inside the walls.
  const geometry::Grid2 grid =
      geometry::Grid2::covering(scene.min_corner() - Eigen::Vector2d::Constant(1.0),
                                scene.max_corner() + Eigen::Vector2d::Constant(1.0), 0.05);
  ScenePrimitives wall_prims;
  for (const BoxPrimitive& b : prims.boxes) {
    if (label_kind(b.label) == ElementKind::kWall) wall_prims.boxes.push_back(b);
  }
  // Walls slightly thickened so that a thin or slanted wall leaves no 4-connected gap.
  const std::vector<std::uint8_t> wall_mask = rasterize_obstacles(wall_prims, grid, 0.0, 1e9, 0.03);
  std::vector<std::uint8_t> outside(grid.size(), 0);
  std::vector<std::size_t> stack;
  for (int x = 0; x < grid.width; ++x) {
    stack.push_back(grid.index({x, 0}));
    stack.push_back(grid.index({x, grid.height - 1}));
  }
  for (int y = 0; y < grid.height; ++y) {
    stack.push_back(grid.index({0, y}));
    stack.push_back(grid.index({grid.width - 1, y}));
  }
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    if (outside[i] || wall_mask[i]) continue;
    outside[i] = 1;
    const geometry::Cell c = grid.cell_at(i);
    const geometry::Cell next[4] = {{c.x + 1, c.y}, {c.x - 1, c.y}, {c.x, c.y + 1}, {c.x, c.y - 1}};
    for (const auto& n : next) {
      if (grid.contains(n) && !outside[grid.index(n)]) stack.push_back(grid.index(n));
    }
  }

  auto check_start = [&](const geometry::Pose2& pose, double radius, const std::string& what,
                         const Where& w) {
    const Eigen::Vector2d p = pose.position();
    for (const BoxPrimitive* b : obstacles) {
      if (b->z_max() < 0.02) continue;
      if (distance_to(footprint_of(*b), p) < radius) {
        reader.fail(w, what + " (" + fmt_m(p.x()) + ", " + fmt_m(p.y()) + ") is inside or within " +
                           fmt_m(radius) + " m of " + describe(scene, b->label));
      }
    }
    const auto cell = grid.cell_in_grid(p);
    if (!cell || outside[grid.index(*cell)] || wall_mask[grid.index(*cell)]) {
      reader.fail(w, what + " (" + fmt_m(p.x()) + ", " + fmt_m(p.y()) +
                         ") is outside the walls (no closed wall surrounds it)");
    }
  };
  check_start(scene.robot_start, kRobotRadiusM, "robot_start", marks.robot_start);
  check_start(scene.person_start, kPersonRadiusM, "person_start", marks.person_start);
  if ((scene.robot_start.position() - scene.person_start.position()).norm() <
      kRobotRadiusM + kPersonRadiusM) {
    reader.fail(marks.person_start, "person_start is within " +
                                        fmt_m(kRobotRadiusM + kPersonRadiusM) +
                                        " m of robot_start (they would overlap)");
  }
}

// ---------------------------------------------------------------------------------------------
// Reading stages: each reads one top-level key of the scene file into `scene` (and where each
// element was written into `marks`), failing at its first problem.

// What "defaults" sets: the fields every desk and wall starts from.
struct DeskDefaults {
  Desk desk;
  Wall wall;
};

// name (required, not empty), description and floor_color.
void parse_header(const MapView& top, const Reader& reader, Scene& scene) {
  scene.name = reader.string(top.require("name"), "name");
  if (scene.name.empty()) reader.fail(top.get("name"), "name must not be empty");
  if (top.has("description"))
    scene.description = reader.string(top.get("description"), "description");
  if (top.has("floor_color"))
    scene.floor_color = reader.color(top.get("floor_color"), "floor_color");
}

// defaults: {desk: {size, top_height, top_thickness, leg_width, color}, wall: {thickness,
// height, color}}, every key optional.
DeskDefaults parse_defaults(const MapView& top, const Reader& reader) {
  DeskDefaults defaults;
  if (!top.has("defaults")) return defaults;
  const MapView dv(reader, top.get("defaults"), "defaults", {"desk", "wall"});
  if (dv.has("desk")) {
    const MapView d(reader, dv.get("desk"), "defaults.desk",
                    {"size", "top_height", "top_thickness", "leg_width", "color"});
    Desk& dd = defaults.desk;
    if (d.has("size")) dd.size_m = reader.positive_vec2(d.get("size"), "size");
    if (d.has("top_height")) dd.top_height_m = reader.positive(d.get("top_height"), "top_height");
    if (d.has("top_thickness")) {
      dd.top_thickness_m = reader.positive(d.get("top_thickness"), "top_thickness");
    }
    if (d.has("leg_width")) dd.leg_width_m = reader.positive(d.get("leg_width"), "leg_width");
    if (d.has("color")) dd.color = reader.color(d.get("color"), "color");
  }
  if (dv.has("wall")) {
    const MapView w(reader, dv.get("wall"), "defaults.wall", {"thickness", "height", "color"});
    Wall& dw = defaults.wall;
    if (w.has("thickness")) dw.thickness_m = reader.positive(w.get("thickness"), "thickness");
    if (w.has("height")) dw.height_m = reader.positive(w.get("height"), "height");
    if (w.has("color")) dw.color = reader.color(w.get("color"), "color");
  }
  return defaults;
}

// walls (required, at least one): {from, to, thickness?, height?, color?}, none of zero length.
void parse_walls(const MapView& top, const Reader& reader, const Wall& defaults, Scene& scene,
                 Marks& marks) {
  const YAML::Node walls = reader.sequence(top.require("walls"), "walls");
  marks.walls_key = where(walls.Mark());
  if (walls.size() == 0) reader.fail(walls, "walls must list at least one wall");
  for (std::size_t i = 0; i < walls.size(); ++i) {
    const std::string what = "wall " + std::to_string(i + 1);
    const MapView m(reader, walls[i], what, {"from", "to", "thickness", "height", "color"});
    Wall w = defaults;
    w.from = reader.vec2(m.require("from"), "from");
    w.to = reader.vec2(m.require("to"), "to");
    if ((w.to - w.from).norm() <= 0.0) reader.fail(m.get("to"), what + " has zero length");
    if (m.has("thickness")) w.thickness_m = reader.positive(m.get("thickness"), "thickness");
    if (m.has("height")) w.height_m = reader.positive(m.get("height"), "height");
    if (m.has("color")) w.color = reader.color(m.get("color"), "color");
    scene.walls.push_back(w);
    marks.walls.push_back(where(walls[i].Mark()));
  }
}

// desks (required, at least one): {id (unique, 1-4095), center, size?, yaw_deg?, top_height?,
// top_thickness?, leg_width?, color?}, with a top thinner than its height and legs that fit.
void parse_desks(const MapView& top, const Reader& reader, const Desk& defaults, Scene& scene,
                 Marks& marks) {
  const YAML::Node desks = reader.sequence(top.require("desks"), "desks");
  marks.desks_key = where(desks.Mark());
  if (desks.size() == 0) reader.fail(desks, "desks must list at least one desk");
  std::map<int, Where> seen_ids;
  for (std::size_t i = 0; i < desks.size(); ++i) {
    const MapView m(
        reader, desks[i], "desk " + std::to_string(i + 1),
        {"id", "center", "size", "yaw_deg", "top_height", "top_thickness", "leg_width", "color"});
    Desk d = defaults;
    const YAML::Node id = m.require("id");
    d.id = reader.integer(id, "id");
    if (d.id < 1 || d.id > 4095)
      reader.fail(id, "desk id must be in 1-4095 (got " + id.Scalar() + ")");
    if (seen_ids.count(d.id)) {
      reader.fail(id, "duplicate desk id " + std::to_string(d.id) + " (first used at line " +
                          std::to_string(seen_ids[d.id].line) + ")");
    }
    seen_ids[d.id] = where(id.Mark());
    d.center = reader.vec2(m.require("center"), "center");
    if (m.has("size")) d.size_m = reader.positive_vec2(m.get("size"), "size");
    if (m.has("yaw_deg")) d.yaw_rad = deg_to_rad(reader.number(m.get("yaw_deg"), "yaw_deg"));
    if (m.has("top_height")) d.top_height_m = reader.positive(m.get("top_height"), "top_height");
    if (m.has("top_thickness")) {
      d.top_thickness_m = reader.positive(m.get("top_thickness"), "top_thickness");
    }
    if (m.has("leg_width")) d.leg_width_m = reader.positive(m.get("leg_width"), "leg_width");
    if (m.has("color")) d.color = reader.color(m.get("color"), "color");
    if (d.top_thickness_m >= d.top_height_m) {
      reader.fail(desks[i], "desk " + std::to_string(d.id) +
                                ": top_thickness must be smaller than top_height");
    }
    if (d.leg_width_m + 0.04 >= std::min(d.size_m.x(), d.size_m.y()) / 2) {
      reader.fail(desks[i],
                  "desk " + std::to_string(d.id) + ": leg_width is too large for its size");
    }
    scene.desks.push_back(d);
    marks.desks.push_back(where(desks[i].Mark()));
    marks.desk_ids.push_back(where(id.Mark()));
  }
}

// boxes (optional): {name?, kind?, center, size, yaw_deg?, base_z?, color?}; an unnamed box is
// called KIND_N, and its colour defaults by kind.
void parse_boxes(const MapView& top, const Reader& reader, Scene& scene, Marks& marks) {
  if (!top.has("boxes")) return;
  const YAML::Node boxes = reader.sequence(top.get("boxes"), "boxes");
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const MapView m(reader, boxes[i], "box " + std::to_string(i + 1),
                    {"name", "kind", "center", "size", "yaw_deg", "base_z", "color"});
    Box b;
    if (m.has("kind")) b.kind = reader.string(m.get("kind"), "kind");
    b.name =
        m.has("name") ? reader.string(m.get("name"), "name") : b.kind + "_" + std::to_string(i + 1);
    b.color = default_box_color(b.kind);
    b.center = reader.vec2(m.require("center"), "center");
    b.size_m = reader.positive_vec3(m.require("size"), "size");
    if (m.has("yaw_deg")) b.yaw_rad = deg_to_rad(reader.number(m.get("yaw_deg"), "yaw_deg"));
    if (m.has("base_z")) b.base_z_m = reader.non_negative(m.get("base_z"), "base_z");
    if (m.has("color")) b.color = reader.color(m.get("color"), "color");
    scene.boxes.push_back(b);
    marks.boxes.push_back(where(boxes[i].Mark()));
  }
}

// chairs (optional): {center, yaw_deg?, color?}.
void parse_chairs(const MapView& top, const Reader& reader, Scene& scene) {
  if (!top.has("chairs")) return;
  const YAML::Node chairs = reader.sequence(top.get("chairs"), "chairs");
  for (std::size_t i = 0; i < chairs.size(); ++i) {
    const MapView m(reader, chairs[i], "chair " + std::to_string(i + 1),
                    {"center", "yaw_deg", "color"});
    Chair c;
    c.center = reader.vec2(m.require("center"), "center");
    if (m.has("yaw_deg")) c.yaw_rad = deg_to_rad(reader.number(m.get("yaw_deg"), "yaw_deg"));
    if (m.has("color")) c.color = reader.color(m.get("color"), "color");
    scene.chairs.push_back(c);
  }
}

// targets.fixed: {desk, offset?} on existing desks, each target (of scene.targets.radius_m)
// fully on its desk's top; appended to scene.targets.fixed.
void parse_fixed_targets(const YAML::Node& node, const Reader& reader, Scene& scene, Marks& marks) {
  TargetOptions& t = scene.targets;
  const YAML::Node fixed = reader.sequence(node, "fixed");
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    const MapView f(reader, fixed[i], "fixed target " + std::to_string(i + 1), {"desk", "offset"});
    FixedTarget ft;
    const YAML::Node desk = f.require("desk");
    ft.desk_id = reader.integer(desk, "desk");
    if (f.has("offset")) ft.offset_m = reader.vec2(f.get("offset"), "offset");
    const Desk* d = scene.find_desk(ft.desk_id);
    if (d == nullptr) {
      reader.fail(desk, "fixed target " + std::to_string(i + 1) + " names desk " +
                            std::to_string(ft.desk_id) + ", which does not exist");
    }
    const Eigen::Vector2d half = 0.5 * d->size_m - Eigen::Vector2d::Constant(t.radius_m);
    if (std::abs(ft.offset_m.x()) > half.x() || std::abs(ft.offset_m.y()) > half.y()) {
      reader.fail(f.has("offset") ? f.get("offset") : fixed[i],
                  "fixed target " + std::to_string(i + 1) + " is not on desk " +
                      std::to_string(ft.desk_id) + "'s top (offset must be within +-" +
                      fmt_m(std::max(half.x(), 0.0)) + " x +-" + fmt_m(std::max(half.y(), 0.0)) +
                      " m of its centre)");
    }
    t.fixed.push_back(ft);
    marks.fixed.push_back(where(fixed[i].Mark()));
  }
}

// targets (optional): {count?, radius?, color?, fixed?}. count must match the fixed targets
// when there are any, else not exceed the desks; by default it is the number of fixed targets,
// or TargetOptions' count capped at the number of desks.
void parse_targets(const MapView& top, const Reader& reader, Scene& scene, Marks& marks) {
  if (!top.has("targets")) {
    scene.targets.count = std::min(scene.targets.count, static_cast<int>(scene.desks.size()));
    return;
  }
  const MapView m(reader, top.get("targets"), "targets", {"count", "radius", "color", "fixed"});
  marks.targets = where(top.get("targets").Mark());
  TargetOptions& t = scene.targets;
  if (m.has("radius")) t.radius_m = reader.positive(m.get("radius"), "radius");
  if (m.has("color")) t.color = reader.color(m.get("color"), "color");
  if (m.has("fixed")) parse_fixed_targets(m.get("fixed"), reader, scene, marks);
  if (m.has("count")) {
    const YAML::Node count = m.get("count");
    t.count = reader.integer(count, "count");
    if (t.count < 0) reader.fail(count, "count must not be negative");
    if (!t.fixed.empty() && t.count != static_cast<int>(t.fixed.size())) {
      reader.fail(count, "count (" + std::to_string(t.count) +
                             ") differs from the number of fixed targets (" +
                             std::to_string(t.fixed.size()) + ")");
    }
    if (t.fixed.empty() && t.count > static_cast<int>(scene.desks.size())) {
      reader.fail(count, "count (" + std::to_string(t.count) + ") exceeds the number of desks (" +
                             std::to_string(scene.desks.size()) + ")");
    }
  } else if (!t.fixed.empty()) {
    t.count = static_cast<int>(t.fixed.size());
  } else {
    t.count = std::min(t.count, static_cast<int>(scene.desks.size()));
  }
}

// A start pose (robot_start or person_start, required): {x, y, yaw_deg?}; `mark` gets its place.
geometry::Pose2 parse_start_pose(const MapView& top, const Reader& reader, const std::string& key,
                                 Where& mark) {
  const YAML::Node node = top.require(key);
  mark = where(node.Mark());
  const MapView m(reader, node, key, {"x", "y", "yaw_deg"});
  geometry::Pose2 p;
  p.x = reader.number(m.require("x"), "x");
  p.y = reader.number(m.require("y"), "y");
  if (m.has("yaw_deg")) p.yaw = deg_to_rad(reader.number(m.get("yaw_deg"), "yaw_deg"));
  return p;
}

// The whole scene file: unknown or repeated top-level keys first (in file order), then one stage
// per key in a fixed order, then the geometric checks.
Scene parse_root(const YAML::Node& root, const Reader& reader) {
  Scene scene;
  Marks marks;
  if (!root.IsDefined() || root.IsNull()) reader.fail(Where{}, "the scene file is empty");
  const MapView top(reader, root, "the scene",
                    {"name", "description", "floor_color", "defaults", "walls", "desks", "boxes",
                     "chairs", "targets", "robot_start", "person_start"});
  parse_header(top, reader, scene);
  const DeskDefaults defaults = parse_defaults(top, reader);
  parse_walls(top, reader, defaults.wall, scene, marks);
  parse_desks(top, reader, defaults.desk, scene, marks);
  parse_boxes(top, reader, scene, marks);
  parse_chairs(top, reader, scene);
  parse_targets(top, reader, scene, marks);
  scene.robot_start = parse_start_pose(top, reader, "robot_start", marks.robot_start);
  scene.person_start = parse_start_pose(top, reader, "person_start", marks.person_start);
  validate_geometry(scene, marks, reader);
  return scene;
}

// ---------------------------------------------------------------------------------------------
// Writing: the shortest decimal that reads back as the same double.

std::string num(double v) {
  char buf[64];
  bool done = false;
  if (std::abs(v) >= 1e-4 && std::abs(v) < 1e15) {
    // Plain decimals for the usual magnitudes (90, not 9e+01).
    for (int decimals = 0; decimals <= 20 && !done; ++decimals) {
      std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
      done = std::strtod(buf, nullptr) == v;
    }
  }
  for (int precision = 1; precision <= 17 && !done; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    done = std::strtod(buf, nullptr) == v;
  }
  std::string s = buf;
  if (s == "-0") s = "0";
  return s;
}

// yaw_deg text whose conversion back to radians gives exactly `yaw_rad` where possible.
std::string yaw_deg(double yaw_rad) {
  const double deg = rad_to_deg(yaw_rad);
  char buf[40];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, deg);
    if (deg_to_rad(std::strtod(buf, nullptr)) == yaw_rad) return num(std::strtod(buf, nullptr));
  }
  std::snprintf(buf, sizeof buf, "%.17g", deg);
  return buf;
}

std::string vec(const Eigen::Vector2d& v) { return "[" + num(v.x()) + ", " + num(v.y()) + "]"; }
std::string vec(const Eigen::Vector3d& v) {
  return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]";
}
std::string rgb(const Rgb& c) {
  return "[" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " + std::to_string(c[2]) +
         "]";
}
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (ch == '\n') {
      out += "\\n";
    } else if (ch == '\t') {
      out += "\\t";
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

}  // namespace

// ---------------------------------------------------------------------------------------------

Scene parse_scene(const std::string& yaml_text, const std::string& name_for_errors) {
  const Reader reader(name_for_errors);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    reader.fail(where(e.mark), "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    reader.fail(where(e.mark), "cannot read YAML: " + e.msg);
  }
  Scene scene = parse_root(root, reader);
  scene.source = name_for_errors;
  return scene;
}

Scene load_scene(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error::in_file(path.string(), "cannot open scene file");
  std::ostringstream text;
  text << in.rdbuf();
  Scene scene = parse_scene(text.str(), path.string());
  scene.source = path;
  return scene;
}

std::string scene_to_yaml(const Scene& scene) {
  std::ostringstream o;
  o << "# coseek scene (metres, z up, yaw in degrees counter-clockwise from +x)\n";
  o << "name: " << quoted(scene.name) << "\n";
  if (!scene.description.empty()) o << "description: " << quoted(scene.description) << "\n";
  o << "floor_color: " << rgb(scene.floor_color) << "\n";
  o << "walls:\n";
  for (const Wall& w : scene.walls) {
    o << "  - {from: " << vec(w.from) << ", to: " << vec(w.to)
      << ", thickness: " << num(w.thickness_m) << ", height: " << num(w.height_m)
      << ", color: " << rgb(w.color) << "}\n";
  }
  o << "desks:\n";
  for (const Desk& d : scene.desks) {
    o << "  - {id: " << d.id << ", center: " << vec(d.center) << ", size: " << vec(d.size_m)
      << ", yaw_deg: " << yaw_deg(d.yaw_rad) << ", top_height: " << num(d.top_height_m)
      << ", top_thickness: " << num(d.top_thickness_m) << ", leg_width: " << num(d.leg_width_m)
      << ", color: " << rgb(d.color) << "}\n";
  }
  if (!scene.boxes.empty()) {
    o << "boxes:\n";
    for (const Box& b : scene.boxes) {
      o << "  - {name: " << quoted(b.name) << ", kind: " << quoted(b.kind)
        << ", center: " << vec(b.center) << ", size: " << vec(b.size_m)
        << ", yaw_deg: " << yaw_deg(b.yaw_rad) << ", base_z: " << num(b.base_z_m)
        << ", color: " << rgb(b.color) << "}\n";
    }
  }
  if (!scene.chairs.empty()) {
    o << "chairs:\n";
    for (const Chair& c : scene.chairs) {
      o << "  - {center: " << vec(c.center) << ", yaw_deg: " << yaw_deg(c.yaw_rad)
        << ", color: " << rgb(c.color) << "}\n";
    }
  }
  o << "targets:\n";
  o << "  count: " << scene.targets.count << "\n";
  o << "  radius: " << num(scene.targets.radius_m) << "\n";
  o << "  color: " << rgb(scene.targets.color) << "\n";
  if (!scene.targets.fixed.empty()) {
    o << "  fixed:\n";
    for (const FixedTarget& f : scene.targets.fixed) {
      o << "    - {desk: " << f.desk_id << ", offset: " << vec(f.offset_m) << "}\n";
    }
  }
  auto pose = [&](const char* key, const geometry::Pose2& p) {
    o << key << ": {x: " << num(p.x) << ", y: " << num(p.y) << ", yaw_deg: " << yaw_deg(p.yaw)
      << "}\n";
  };
  pose("robot_start", scene.robot_start);
  pose("person_start", scene.person_start);
  return o.str();
}

fs::path scenes_dir() {
  if (const char* env = std::getenv("COSEEK_SCENES_DIR"); env != nullptr && *env != '\0') {
    return fs::path(env);
  }
#ifdef COSEEK_SOURCE_SCENES_DIR
  if (fs::is_directory(COSEEK_SOURCE_SCENES_DIR)) return fs::path(COSEEK_SOURCE_SCENES_DIR);
#endif
#ifdef COSEEK_INSTALL_SCENES_DIR
  return fs::path(COSEEK_INSTALL_SCENES_DIR);
#else
  return fs::path("datasets/scenes");
#endif
}

std::vector<std::string> shipped_scene_names() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(scenes_dir(), ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".yaml") {
      names.push_back(entry.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

fs::path resolve_scene(const std::string& name_or_path) {
  const fs::path as_path(name_or_path);
  const bool looks_like_path = name_or_path.find('/') != std::string::npos ||
                               as_path.extension() == ".yaml" || as_path.extension() == ".yml";
  if (fs::is_regular_file(as_path)) return as_path;
  if (looks_like_path) throw Error::in_file(name_or_path, "no such scene file");
  const fs::path shipped = scenes_dir() / (name_or_path + ".yaml");
  if (fs::is_regular_file(shipped)) return shipped;
  std::string list;
  for (const std::string& n : shipped_scene_names()) list += (list.empty() ? "" : ", ") + n;
  throw Error("unknown scene '" + name_or_path +
              "': neither a file nor a shipped scene (shipped: " +
              (list.empty() ? "none found in " + scenes_dir().string() : list) + ")");
}

std::vector<Target> place_targets(const Scene& scene, std::uint64_t seed) {
  std::vector<Target> out;
  const double r = scene.targets.radius_m;
  auto on_desk = [&](const Desk& d, const Eigen::Vector2d& offset) {
    const geometry::Pose2 desk_pose{d.center.x(), d.center.y(), d.yaw_rad};
    const Eigen::Vector2d p = desk_pose.transform(offset);
    return Target{d.id, Eigen::Vector3d(p.x(), p.y(), d.top_height_m + r), r};
  };
  if (!scene.targets.fixed.empty()) {
    for (const FixedTarget& f : scene.targets.fixed) {
      const Desk* d = scene.find_desk(f.desk_id);
      if (d == nullptr) throw Error("target on unknown desk " + std::to_string(f.desk_id));
      out.push_back(on_desk(*d, f.offset_m));
    }
    return out;
  }
  const std::size_t n = scene.desks.size();
  const std::size_t count =
      std::min<std::size_t>(static_cast<std::size_t>(std::max(0, scene.targets.count)), n);
  coseek::Rng rng(coseek::derive_seed(seed, "targets"));
  // Partial Fisher-Yates over desk indices: `count` distinct desks.
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  // Margin from the top's edges (m): the apple rests fully on the top, clear of the edge.
  const double margin = r + 0.05;
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t j =
        i + std::min(n - i - 1,
                     static_cast<std::size_t>(coseek::uniform01(rng) * static_cast<double>(n - i)));
    std::swap(order[i], order[j]);
    const Desk& d = scene.desks[order[i]];
    const Eigen::Vector2d half =
        (0.5 * d.size_m - Eigen::Vector2d::Constant(margin)).cwiseMax(Eigen::Vector2d::Zero());
    const double u = 2.0 * coseek::uniform01(rng) - 1.0;
    const double v = 2.0 * coseek::uniform01(rng) - 1.0;
    out.push_back(on_desk(d, Eigen::Vector2d(u * half.x(), v * half.y())));
  }
  return out;
}

}  // namespace coseek::sim
