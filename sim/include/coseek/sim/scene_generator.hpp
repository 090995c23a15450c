#pragma once
// Random office layouts (rooms joined by door openings, rows of desks, shelves and cabinets along
// the walls) and the reachability check every scene must pass: each desk top is viewable from
// free floor that a disc robot can reach from robot_start.

#include <cstdint>
#include <string>
#include <vector>

#include "coseek/sim/scene.hpp"

namespace coseek::sim {

struct ReachabilityOptions {
  double resolution_m = 0.05;
  double robot_radius_m = 0.25;  // obstacles are inflated by this
  // Every primitive reaching into this height band blocks the robot's body.
  double z_min_m = 0.02;
  double z_max_m = 1.9;
  // A viewing spot for a desk is a reachable cell within this distance of the desk top's edge,
  // with a clear line of sight to the top: no obstacle reaching above view_blocker_height_m
  // (walls, shelves, partitions; about the robot's camera height) in between.
  double view_distance_m = 1.2;
  double view_blocker_height_m = 1.2;
};

struct ReachabilityReport {
  bool start_free = false;             // robot_start is not inside an inflated obstacle
  bool person_reachable = false;       // person_start lies in the robot's reachable free space
  std::vector<int> unreachable_desks;  // ids of desks without a reachable viewing spot
  std::size_t reachable_cells = 0;
  double reachable_area_m2 = 0.0;

  [[nodiscard]] bool ok() const {
    return start_free && person_reachable && unreachable_desks.empty();
  }
  // One line: "every desk reachable" or what fails.
  [[nodiscard]] std::string message() const;
};

// Rasterises the scene's obstacles (inflated by the robot radius), flood-fills the free cells
// 4-connected from robot_start and looks for a viewing spot next to every desk: a reachable cell
// near the top from which the segment to the top's nearest point or to its centre crosses no
// tall obstacle.
[[nodiscard]] ReachabilityReport check_desk_reachability(const Scene& scene,
                                                         const ReachabilityOptions& options = {});

struct GeneratorOptions {
  std::uint64_t seed = 1;
  int desks = 12;
  int rooms = 1;
  std::string name;  // empty: "generated_s<seed>_d<desks>_r<rooms>"
  double floor_area_per_desk_m2 = 9.0;
  double door_width_m = 1.0;
  double wall_thickness_m = 0.12;
  double chair_probability = 0.5;
  int max_attempts = 40;  // layouts tried (growing the floor) before giving up
  ReachabilityOptions reachability;
};

// A valid scene (it passes load_scene's validation and check_desk_reachability) with exactly
// `desks` desks in `rooms` rooms. Deterministic for a given options value. Throws coseek::Error
// when the request is impossible (desks < 1, rooms < 1) or no valid layout was found.
[[nodiscard]] Scene generate_scene(const GeneratorOptions& options);

}  // namespace coseek::sim
