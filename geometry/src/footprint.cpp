// Footprint collision with FCL: one cylinder against a broad-phase tree of boxes.

#include "coseek/geometry/footprint.hpp"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/broadphase/default_broadphase_callbacks.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/narrowphase/collision_object.h>

#include <cmath>
#include <limits>

#include "coseek/core/error.hpp"

namespace coseek::geometry {

struct FootprintChecker::Impl {
  FootprintOptions options;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> boxes;
  fcl::DynamicAABBTreeCollisionManagerd manager;
  std::shared_ptr<fcl::Cylinderd> cylinder;

  fcl::CollisionObjectd robot_at(const Eigen::Vector2d& xy) const {
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    tf.translation() = Eigen::Vector3d(xy.x(), xy.y(), 0.5 * options.height_m);
    return fcl::CollisionObjectd(cylinder, tf);
  }
};

FootprintChecker::FootprintChecker(const std::vector<OrientedBox>& obstacles,
                                   const FootprintOptions& options)
    : impl_(std::make_unique<Impl>()) {
  if (!(options.radius_m > 0.0) || !(options.height_m > 0.0)) {
    throw Error("footprint: radius_m and height_m must be positive");
  }
  impl_->options = options;
  impl_->cylinder = std::make_shared<fcl::Cylinderd>(options.radius_m, options.height_m);
  for (const OrientedBox& b : obstacles) {
    if (!(b.size.minCoeff() > 0.0) || !b.center.allFinite() || !std::isfinite(b.yaw_rad)) {
      throw Error("footprint: obstacle boxes need finite centres and positive sizes");
    }
    auto shape = std::make_shared<fcl::Boxd>(b.size.x(), b.size.y(), b.size.z());
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    tf.translation() = b.center;
    tf.linear() = Eigen::AngleAxisd(b.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    impl_->boxes.push_back(std::make_unique<fcl::CollisionObjectd>(shape, tf));
    impl_->manager.registerObject(impl_->boxes.back().get());
  }
  impl_->manager.setup();
}

FootprintChecker::~FootprintChecker() = default;
FootprintChecker::FootprintChecker(FootprintChecker&&) noexcept = default;
FootprintChecker& FootprintChecker::operator=(FootprintChecker&&) noexcept = default;

bool FootprintChecker::collides(const Eigen::Vector2d& xy) const {
  if (impl_->boxes.empty()) return false;
  fcl::CollisionObjectd robot = impl_->robot_at(xy);
  fcl::DefaultCollisionData<double> data;
  impl_->manager.collide(&robot, &data, fcl::DefaultCollisionFunction<double>);
  return data.result.isCollision();
}

double FootprintChecker::clearance_m(const Eigen::Vector2d& xy) const {
  if (impl_->boxes.empty()) return std::numeric_limits<double>::infinity();
  if (collides(xy)) return 0.0;
  fcl::CollisionObjectd robot = impl_->robot_at(xy);
  fcl::DefaultDistanceData<double> data;
  impl_->manager.distance(&robot, &data, fcl::DefaultDistanceFunction<double>);
  return std::max(0.0, data.result.min_distance);
}

}  // namespace coseek::geometry
