#pragma once
// The robot's next action (thesis 3.4): Object Exploration (a viewpoint on a desk whose surface
// neither agent has covered, after Miake et al.) or Frontier Exploration (the nearest reachable
// frontier outside the person's visited and predicted areas).

#include <cstddef>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/footprint.hpp"
#include "coseek/geometry/pose.hpp"
#include "coseek/mapping/frontiers.hpp"
#include "coseek/mapping/label_map.hpp"
#include "coseek/reasoning/person_questions.hpp"
#include "coseek/reasoning/reason.hpp"

namespace coseek::mapping {
class VoxelMap;
}
namespace coseek::geometry {
class SpeedMap;
}

namespace coseek::reasoning {

struct ActionPlanningOptions {
  // Robot motion (its travel-time field on the inflated occupancy grid).
  double robot_speed_mps = 0.5;
  double robot_radius_m = 0.25;  // inflation radius; the footprint must be collision-free
  // Viewpoint candidates (Miake et al., thesis 3.4): positions around the desk on a lattice of
  // this spacing, between the two distances from the desk surface.
  double candidate_spacing_m = 0.5;
  double min_desk_distance_m = 0.4;
  double max_desk_distance_m = 2.0;
  double yaw_step_rad = geometry::kPi / 3.0;           // head yaw in 60 degree steps
  std::vector<double> tilts_rad = {-0.9, -0.6, -0.3};  // a few head tilts (negative looks down)
  // Camera frustum (Xtion-like) and heights.
  double horizontal_fov_rad = 58.0 * geometry::kPi / 180.0;
  double vertical_fov_rad = 45.0 * geometry::kPi / 180.0;
  double camera_height_m = 1.0;  // sim::HeadOptions::mount_height_m
  double desk_height_m = 0.72;
  double max_view_range_m = 3.5;
  // Occlusion in the voxel map (PlanningInput::voxels): the view ray ends this far above the
  // desk-top point (at least one voxel, so that the desk's own top voxels never hide it), and
  // unknown voxels let the view through unless this is set (the space over an unseen desk top is
  // mostly unknown).
  double voxel_clearance_m = 0.05;
  bool unknown_voxels_block = false;
  // Miake et al.: gain = visible unseen cells x exp(-travel_decay_per_s x travel time).
  double travel_decay_per_s = 0.1;
  // Skip candidate positions whose best possible gain cannot beat the current best.
  bool prune = true;
  // thesis 3.4: a frontier counts as inside the person's area when at least this fraction of its
  // cells lie within person_area_radius_m of a cell flagged searched / predicted / person path.
  double person_area_radius_m = 0.5;
  double person_area_fraction = 0.5;
  // thesis 4.1.1 and 3.4: a prediction written into the LabelMap takes its desks out of the
  // robot's exploration destinations, as an estimation does (cells flagged predicted for the
  // person need no view). Off: only the robot's and the person's searches count.
  bool leave_predicted_desks = true;
};

enum class ActionKind { kObjectExploration, kFrontierExploration, kNone };
[[nodiscard]] const char* to_string(ActionKind k);  // "object-exploration", ...

struct PlanningStats {
  std::size_t desks_with_unseen_surface = 0;
  std::size_t candidate_positions = 0;  // lattice positions generated
  std::size_t rejected_footprint = 0;   // in collision (inflated grid; the footprint checker
                                        // only for reachable candidates that are not pruned)
  std::size_t unreachable = 0;
  std::size_t pruned = 0;     // skipped by the bound
  std::size_t evaluated = 0;  // positions whose poses were scored
  std::size_t rays_cast = 0;  // line-of-sight tests (grid or voxel rays)
  std::size_t frontiers_excluded = 0;
  std::size_t frontiers_unreachable = 0;
};

struct PlannedAction {
  ActionKind kind = ActionKind::kNone;
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();  // the viewpoint (world)
  double yaw_rad = 0.0;
  double tilt_rad = 0.0;
  int target_id = -1;  // the desk or frontier
  double travel_time_s = 0.0;
  std::size_t visible_cells = 0;  // unseen desk cells in view (object exploration)
  double gain = 0.0;
  PlanningStats stats;
  Reason reason;
};

// What plan_action keeps between calls (PlanningInput::viewpoint_cache): per desk, the unseen
// cells each scored candidate position sees per head pose, reused while the desk's unseen cells,
// the states and desk ids of every cell its view rays can cross, the grid and the view options
// are unchanged, so the result is the same as without it. Grid occlusion only: ignored with
// PlanningInput::voxels.
class ViewpointCache {
 public:
  ViewpointCache();
  ~ViewpointCache();
  ViewpointCache(ViewpointCache&&) noexcept;
  ViewpointCache& operator=(ViewpointCache&&) noexcept;

  struct Stats {
    std::size_t reused = 0;  // candidate positions whose counts were reused
    std::size_t scored = 0;  // candidate positions scored (rays cast)
  };
  [[nodiscard]] const Stats& stats() const;

  struct Impl;  // action_planning.cpp
  [[nodiscard]] Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

struct PlanningInput {
  const mapping::LabelMap* map = nullptr;  // states, desk ids and coverage
  std::vector<mapping::Frontier> frontiers;
  Eigen::Vector2d robot_m = Eigen::Vector2d::Zero();
  // Optional exact body check on top of the inflated grid, for viewpoint candidates and frontier
  // goal cells: geometry::FootprintChecker against a scene's boxes, or
  // mapping::VoxelBodyChecker against the robot's own voxel map (what the robot agent sets).
  const geometry::BodyCheck* footprint = nullptr;
  // Optional 3D occlusion: with a voxel map, a desk cell is in line of sight when the 3D segment
  // from the camera to the point above its desk top crosses no occupied voxel (the 2D grid is
  // then not used for line of sight); without one, the occupancy grid's cells on the segment.
  const mapping::VoxelMap* voxels = nullptr;
  // Optional: the caller's up-to-date inflated speed map of `map`'s states (same grid, speed
  // robot_speed_mps, inflation robot_radius_m, unknown cells impassable), so that plan_action
  // need not build it; ignored (and built) when its grid or options differ.
  const geometry::SpeedMap* speeds = nullptr;
  // Optional: viewpoint counts kept between calls (the same result, fewer rays).
  ViewpointCache* viewpoint_cache = nullptr;
};

// thesis 3.4: Object Exploration while a detected desk has cells neither seen by the robot nor
// searched by the person (and a reachable viewpoint sees some of them); else Frontier Exploration.
[[nodiscard]] PlannedAction plan_action(const PlanningInput& input,
                                        const ActionPlanningOptions& options = {});

// Unseen desk cells visible from a pose (the gain's count, without the travel term). Occlusion
// without `voxels`: the occupancy grid's cells on the segment (walls and unknown cells block;
// desk cells, lower than the camera, do not); with `voxels`: occupied voxels on the 3D segment
// (see PlanningInput::voxels and ActionPlanningOptions::voxel_clearance_m).
[[nodiscard]] std::size_t visible_unseen_cells(const mapping::LabelMap& map,
                                               const Eigen::Vector2d& position, double yaw_rad,
                                               double tilt_rad, int desk_id,
                                               const ActionPlanningOptions& options = {},
                                               const mapping::VoxelMap* voxels = nullptr);

// thesis 4.4.1: the robot records every reached viewpoint as a desk or frontier viewpoint.
void record_reached(RobotSearchHistory& history, const PlannedAction& action);

}  // namespace coseek::reasoning
