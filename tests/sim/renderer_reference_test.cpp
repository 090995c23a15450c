// The camera against a brute-force reference: every pixel's ray intersected with every primitive
// of the shipped office (slab test per box, quadratic per sphere and cylinder), in double.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "coseek/core/random.hpp"
#include "coseek/geometry/pose.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensor_poses.hpp"
#include "coseek/sim/sensors.hpp"

namespace coseek::sim {
namespace {

constexpr double kNone = std::numeric_limits<double>::infinity();

// Nearest t > 0 where o + t d meets the (yawed) box; from inside, where it leaves it.
double hit_box(const BoxPrimitive& b, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
  const Eigen::Vector3d p0 = o - b.center;
  const Eigen::Vector3d p(c * p0.x() + s * p0.y(), -s * p0.x() + c * p0.y(), p0.z());
  const Eigen::Vector3d q(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  double t_in = -kNone, t_out = kNone;
  for (int a = 0; a < 3; ++a) {
    const double h = b.half_extents[a];
    if (q[a] == 0.0) {
      if (std::abs(p[a]) > h) return kNone;
      continue;
    }
    const double t1 = (-h - p[a]) / q[a], t2 = (h - p[a]) / q[a];
    t_in = std::max(t_in, std::min(t1, t2));
    t_out = std::min(t_out, std::max(t1, t2));
  }
  if (t_out < t_in || t_out <= 0.0) return kNone;
  return t_in > 0.0 ? t_in : t_out;
}

double hit_sphere(const Eigen::Vector3d& c, double r, const Eigen::Vector3d& o,
                  const Eigen::Vector3d& d) {
  const Eigen::Vector3d p = o - c;
  const double qa = d.squaredNorm(), qb = p.dot(d), qc = p.squaredNorm() - r * r;
  const double disc = qb * qb - qa * qc;
  if (disc < 0.0) return kNone;
  const double t1 = (-qb - std::sqrt(disc)) / qa, t2 = (-qb + std::sqrt(disc)) / qa;
  return t1 > 0.0 ? t1 : (t2 > 0.0 ? t2 : kNone);
}

double hit_cylinder(const CylinderPrimitive& cyl, const Eigen::Vector3d& o,
                    const Eigen::Vector3d& d) {
  double best = kNone;
  const double px = o.x() - cyl.center.x(), py = o.y() - cyl.center.y();
  const double qa = d.x() * d.x() + d.y() * d.y(), qb = px * d.x() + py * d.y();
  const double qc = px * px + py * py - cyl.radius_m * cyl.radius_m;
  const double disc = qb * qb - qa * qc;
  if (qa > 0.0 && disc >= 0.0) {
    for (const double t : {(-qb - std::sqrt(disc)) / qa, (-qb + std::sqrt(disc)) / qa}) {
      const double z = o.z() + t * d.z();
      if (t > 0.0 && z >= cyl.z_min && z <= cyl.z_max) best = std::min(best, t);
    }
  }
  if (d.z() != 0.0) {
    for (const double zc : {cyl.z_min, cyl.z_max}) {
      const double t = (zc - o.z()) / d.z();
      const double x = px + t * d.x(), y = py + t * d.y();
      if (t > 0.0 && x * x + y * y <= cyl.radius_m * cyl.radius_m) best = std::min(best, t);
    }
  }
  return best;
}

TEST(RendererReference, OfficeFramesMatchBruteForceRayCasting) {
  const Scene scene = load_scene(resolve_scene("office"));
  const ScenePrimitives prims = build_primitives(scene, place_targets(scene, 3));
  CameraOptions cam;
  cam.depth_noise = false;
  cam.intrinsics = perception::CameraIntrinsics::from_fov(160, 120, 58.0, 45.0);
  Renderer renderer(prims, cam);
  const Eigen::Vector2d person = scene.person_start.position();
  renderer.set_person(person);
  ScenePrimitives all = prims;
  append_person(all, person);

  std::vector<Eigen::Isometry3d> poses;
  for (const SensorPose& p : sample_sensor_poses(scene, prims, 8, 5)) {
    poses.push_back(camera_pose(p.base, p.pan_rad, p.tilt_rad));
  }
  // Close to the person, looking at it and down at the floor under the camera.
  const geometry::Pose2 near_person{person.x() - 0.6, person.y(), 0.0};
  poses.push_back(camera_pose(near_person, 0.0, -0.2));
  poses.push_back(camera_pose(near_person, 0.3, -1.2));
  // A target on a desk, seen from above.
  ASSERT_FALSE(prims.spheres.empty());
  const Eigen::Vector3d apple = prims.spheres[0].center;
  poses.push_back(camera_pose(geometry::Pose2{apple.x() - 0.7, apple.y(), 0.0}, 0.0, -0.45));

  const perception::CameraIntrinsics& k = cam.intrinsics;
  std::size_t pixels = 0, label_mismatch = 0, depth_checked = 0;
  std::size_t curved = 0;
  for (const Eigen::Isometry3d& pose : poses) {
    coseek::Rng rng(1);
    const perception::RgbdFrame f = renderer.render_rgbd(pose, 0.0, rng);
    const Eigen::Vector3d o = pose.translation();
    for (int v = 0; v < k.height; ++v) {
      for (int u = 0; u < k.width; ++u) {
        const Eigen::Vector3d d =
            pose.linear() * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
        double best = kNone;
        Label label = 0;
        auto take = [&](double t, Label l) {
          if (t < best) {
            best = t;
            label = l;
          }
        };
        for (const BoxPrimitive& b : all.boxes) take(hit_box(b, o, d), b.label);
        for (const SpherePrimitive& s : all.spheres) {
          take(hit_sphere(s.center, s.radius_m, o, d), s.label);
        }
        for (const CylinderPrimitive& c : all.cylinders) take(hit_cylinder(c, o, d), c.label);
        const std::size_t p = static_cast<std::size_t>(v) * k.width + u;
        ++pixels;
        if (f.labels[p] != label) {
          ++label_mismatch;
          continue;
        }
        const ElementKind kind = label_kind(label);
        curved += kind == ElementKind::kTarget || kind == ElementKind::kPerson;
        // d has unit z in the camera frame: the ray parameter is the depth.
        const bool valid = best >= k.min_depth_m && best <= k.max_depth_m;
        if (!valid) {
          EXPECT_EQ(f.depth_m[p], 0.0f) << u << " " << v;
          continue;
        }
        // Within a hair of the range's ends either answer is right.
        if (std::abs(best - k.min_depth_m) < 1e-5 || std::abs(best - k.max_depth_m) < 1e-5) {
          continue;
        }
        ++depth_checked;
        EXPECT_NEAR(f.depth_m[p], best, 2e-5 * best) << u << " " << v;
      }
    }
  }
  // Only pixels whose centre lies on an edge between two surfaces may differ.
  EXPECT_LT(static_cast<double>(label_mismatch), 1e-3 * pixels);
  EXPECT_GT(depth_checked, pixels / 4);
  EXPECT_GT(curved, 200u);
}

}  // namespace
}  // namespace coseek::sim
