#pragma once
// Robot footprint collision for candidate viewpoints: an upright cylinder (FCL) against walls,
// desks and boxes given as oriented boxes standing on the floor plane z = 0. BodyCheck is what the
// planner asks; mapping::VoxelBodyChecker answers it from a voxel map instead of boxes.

#include <memory>
#include <vector>

#include <Eigen/Core>

namespace coseek::geometry {

// A box: centre (m, world), full size along its own axes (m), yaw about +z (rad).
struct OrientedBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Ones();
  double yaw_rad = 0.0;
};

struct FootprintOptions {
  double radius_m = 0.25;  // the robot's footprint radius
  double height_m = 1.2;   // cylinder from z = 0 up to this height
};

// Whether the robot's body fits at a floor position (reasoning::PlanningInput::footprint).
class BodyCheck {
 public:
  virtual ~BodyCheck() = default;
  // True when the robot standing at xy (floor position) touches an obstacle.
  [[nodiscard]] virtual bool collides(const Eigen::Vector2d& xy) const = 0;
};

class FootprintChecker final : public BodyCheck {
 public:
  explicit FootprintChecker(const std::vector<OrientedBox>& obstacles,
                            const FootprintOptions& options = {});
  ~FootprintChecker() override;
  FootprintChecker(FootprintChecker&&) noexcept;
  FootprintChecker& operator=(FootprintChecker&&) noexcept;
  FootprintChecker(const FootprintChecker&) = delete;
  FootprintChecker& operator=(const FootprintChecker&) = delete;

  [[nodiscard]] bool collides(const Eigen::Vector2d& xy) const override;
  // Distance (m) from the footprint cylinder at xy to the nearest obstacle; 0 when colliding.
  [[nodiscard]] double clearance_m(const Eigen::Vector2d& xy) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coseek::geometry
