#pragma once
// The robot's body against its own voxel map (FCL): an upright cylinder, from the lowest height
// the voxel map has to watch (below it the laser plane sees everything, and the floor's own
// voxels lie there) up to the top of the body, collided with the OcTree's occupied leaves
// (fcl::OcTree). Unknown voxels count as free: the laser grid's unknown cells are impassable
// anyway, and the head camera maps what lies ahead before the base gets there; counting them
// would block every floor cell the camera has not yet looked at from 1 m, most of what the laser
// has mapped (docs/robot_agent.md, "Body").

#include <memory>

#include <Eigen/Core>

#include "coseek/geometry/footprint.hpp"
#include "coseek/mapping/voxel_map.hpp"

namespace coseek::mapping {

struct VoxelBodyOptions {
  double radius_m = 0.215;   // HSR: 430 mm base diameter
  double bottom_z_m = 0.35;  // RobotOptions::obstacle_min_z_m
  double top_z_m = 1.0;      // HSR: 1005 mm with the torso down
};

class VoxelBodyChecker final : public geometry::BodyCheck {
 public:
  // Keeps a reference to `map`, which must outlive the checker; the map may change in between
  // (every call sees its current tree). Throws coseek::Error for a non-positive radius or a top
  // not above the bottom.
  explicit VoxelBodyChecker(const VoxelMap& map, const VoxelBodyOptions& options = {});
  ~VoxelBodyChecker() override;
  VoxelBodyChecker(const VoxelBodyChecker&) = delete;
  VoxelBodyChecker& operator=(const VoxelBodyChecker&) = delete;

  // True when the body standing at xy touches an occupied voxel (its cube, not its centre).
  [[nodiscard]] bool collides(const Eigen::Vector2d& xy) const override;
  [[nodiscard]] const VoxelBodyOptions& options() const { return options_; }

 private:
  struct Impl;
  VoxelBodyOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coseek::mapping
