// The robot's body against the voxel map with FCL's OctoMap support (fcl::OcTree): the
// traversal descends only into nodes whose box meets the cylinder and tests the occupied leaves
// (occupancy at least the tree's threshold); absent (unknown) nodes are never entered.

#include "coseek/mapping/voxel_body.hpp"

#include <fcl/geometry/octree/octree.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include <cmath>

#include "coseek/core/error.hpp"

namespace coseek::mapping {

struct VoxelBodyChecker::Impl {
  std::shared_ptr<fcl::OcTreed> octree;
  std::shared_ptr<fcl::Cylinderd> cylinder;
};

VoxelBodyChecker::VoxelBodyChecker(const VoxelMap& map, const VoxelBodyOptions& options)
    : options_(options), impl_(std::make_unique<Impl>()) {
  if (!(options.radius_m > 0.0) || !std::isfinite(options.radius_m))
    throw Error("robot body: body_radius_m must be positive");
  if (!(options.top_z_m > options.bottom_z_m) || !std::isfinite(options.top_z_m) ||
      !std::isfinite(options.bottom_z_m))
    throw Error("robot body: body_height_m must lie above obstacle_min_z_m");
  // fcl::OcTree holds the tree by shared pointer; the map owns it (no-op deleter). Its bounding
  // box is the whole key range, so the wrapper stays valid while the tree's content changes.
  const std::shared_ptr<const octomap::OcTree> tree(&map.tree(), [](const octomap::OcTree*) {});
  impl_->octree = std::make_shared<fcl::OcTreed>(tree);
  impl_->cylinder =
      std::make_shared<fcl::Cylinderd>(options.radius_m, options.top_z_m - options.bottom_z_m);
}

VoxelBodyChecker::~VoxelBodyChecker() = default;

bool VoxelBodyChecker::collides(const Eigen::Vector2d& xy) const {
  fcl::Transform3d body_tf = fcl::Transform3d::Identity();
  body_tf.translation() =
      Eigen::Vector3d(xy.x(), xy.y(), 0.5 * (options_.bottom_z_m + options_.top_z_m));
  const fcl::CollisionObjectd body(impl_->cylinder, body_tf);
  const fcl::CollisionObjectd voxels(impl_->octree, fcl::Transform3d::Identity());
  fcl::CollisionRequestd request;  // one contact: the traversal stops at the first
  fcl::CollisionResultd result;
  fcl::collide(&voxels, &body, request, result);
  return result.isCollision();
}

}  // namespace coseek::mapping
