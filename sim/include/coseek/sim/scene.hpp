#pragma once
// An indoor world: walls, desks, static boxes, chairs, target objects, start poses. Metres, z up,
// yaw in radians (the YAML file gives yaw_deg). The file format is documented in README.md
// ("Scene files"); load_scene() validates it and reports FILE:LINE:COLUMN on error.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/pose.hpp"

namespace coseek::sim {

using Rgb = std::array<std::uint8_t, 3>;

struct Wall {
  Eigen::Vector2d from = Eigen::Vector2d::Zero();
  Eigen::Vector2d to = Eigen::Vector2d::Zero();
  double thickness_m = 0.1;
  double height_m = 2.5;
  Rgb color{200, 200, 195};
};

// A desk: a thin top at top_height_m and four square legs at its corners. A planar laser at
// 0.3 m sees the legs only.
struct Desk {
  int id = 0;  // unique, >= 1 (the id written in label images)
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  Eigen::Vector2d size_m{1.2, 0.7};  // along the desk's own x (width) and y (depth)
  double yaw_rad = 0.0;
  double top_height_m = 0.72;  // height of the upper surface
  double top_thickness_m = 0.03;
  double leg_width_m = 0.05;
  Rgb color{150, 110, 70};

  // Corners of the top in world coordinates, counter-clockwise.
  [[nodiscard]] std::array<Eigen::Vector2d, 4> corners() const;
};

// A static box standing on the floor (or at base_z_m): shelf, cabinet, partition, ...
struct Box {
  std::string name;
  std::string kind = "box";  // free text: shelf, cabinet, partition, ...
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  Eigen::Vector3d size_m{1.0, 0.4, 1.8};  // x, y (before yaw) and height
  double yaw_rad = 0.0;
  double base_z_m = 0.0;
  Rgb color{120, 120, 140};

  [[nodiscard]] std::array<Eigen::Vector2d, 4> corners() const;
};

struct Chair {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double yaw_rad = 0.0;  // the direction the sitter faces
  Rgb color{40, 40, 45};
};

// A target placed by the scene file: on desk `desk_id` at `offset_m` from its centre (desk frame).
struct FixedTarget {
  int desk_id = 0;
  Eigen::Vector2d offset_m = Eigen::Vector2d::Zero();
};

struct TargetOptions {
  int count = 3;           // drawn at random per trial when `fixed` is empty
  double radius_m = 0.04;  // an apple
  std::vector<FixedTarget> fixed;
  Rgb color{200, 20, 20};
};

// One target object in the world (a red sphere resting on a desk top).
struct Target {
  int desk_id = 0;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius_m = 0.04;
};

struct Scene {
  std::string name;
  std::string description;
  std::filesystem::path source;  // file the scene was read from, if any
  std::vector<Wall> walls;
  std::vector<Desk> desks;
  std::vector<Box> boxes;
  std::vector<Chair> chairs;
  TargetOptions targets;
  geometry::Pose2 robot_start;
  geometry::Pose2 person_start;
  Rgb floor_color{170, 170, 165};

  // Axis-aligned bounds of everything in the scene (walls included), in the plane.
  [[nodiscard]] Eigen::Vector2d min_corner() const;
  [[nodiscard]] Eigen::Vector2d max_corner() const;
  [[nodiscard]] const Desk* find_desk(int id) const;
};

// Reads and validates a scene file. Throws coseek::Error "FILE:LINE:COLUMN: problem" on an unknown
// key, a wrong type, a negative size, a desk intersecting a wall, a start pose inside an obstacle,
// a target not on a desk, duplicate desk ids, ...
[[nodiscard]] Scene load_scene(const std::filesystem::path& path);
// Parses scene text; `name_for_errors` is used as FILE in messages.
[[nodiscard]] Scene parse_scene(const std::string& yaml_text, const std::string& name_for_errors);
// Writes a scene in the same format (round-trips through load_scene).
[[nodiscard]] std::string scene_to_yaml(const Scene& scene);

// A shipped scene by name ("office", "lab", "open_plan") or a path to a file.
[[nodiscard]] std::filesystem::path resolve_scene(const std::string& name_or_path);
// Names of the shipped scenes, sorted.
[[nodiscard]] std::vector<std::string> shipped_scene_names();
// The folder of shipped scenes: $COSEEK_SCENES_DIR, else the source tree's datasets/scenes, else
// the installed share/coseek/scenes.
[[nodiscard]] std::filesystem::path scenes_dir();

// The targets of one trial: the fixed ones, or `count` drawn at random (distinct desks, inside
// the desk top with a margin) from `seed`.
[[nodiscard]] std::vector<Target> place_targets(const Scene& scene, std::uint64_t seed);

}  // namespace coseek::sim
