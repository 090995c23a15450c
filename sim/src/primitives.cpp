#include "coseek/sim/primitives.hpp"

#include <algorithm>
#include <cmath>

namespace coseek::sim {
namespace {

BoxPrimitive make_box(const Eigen::Vector2d& center_xy, double sx, double sy, double z0, double z1,
                      double yaw, const Rgb& color, Label label) {
  BoxPrimitive b;
  b.center = Eigen::Vector3d(center_xy.x(), center_xy.y(), 0.5 * (z0 + z1));
  b.half_extents = Eigen::Vector3d(0.5 * sx, 0.5 * sy, 0.5 * (z1 - z0));
  b.yaw_rad = yaw;
  b.color = color;
  b.label = label;
  return b;
}

}  // namespace

ScenePrimitives build_primitives(const Scene& scene, const std::vector<Target>& targets) {
  ScenePrimitives out;
  // Floor: a thin slab whose top face is z = 0.
  {
    const Eigen::Vector2d lo = scene.min_corner(), hi = scene.max_corner();
    const Eigen::Vector2d c = 0.5 * (lo + hi);
    const Eigen::Vector2d s = (hi - lo) + Eigen::Vector2d::Constant(2.0);
    out.boxes.push_back(make_box(c, s.x(), s.y(), -0.05, 0.0, 0.0, scene.floor_color,
                                 make_label(ElementKind::kFloor, 0)));
  }
  for (std::size_t i = 0; i < scene.walls.size(); ++i) {
    const Wall& w = scene.walls[i];
    const Eigen::Vector2d d = w.to - w.from;
    const double len = d.norm();
    if (len <= 0) continue;
    // Extend by half the thickness at both ends so that corners close.
    out.boxes.push_back(make_box(0.5 * (w.from + w.to), len + w.thickness_m, w.thickness_m, 0.0,
                                 w.height_m, std::atan2(d.y(), d.x()), w.color,
                                 make_label(ElementKind::kWall, static_cast<int>(i))));
  }
  for (const Desk& d : scene.desks) {
    const double z_top = d.top_height_m, z_under = d.top_height_m - d.top_thickness_m;
    out.boxes.push_back(make_box(d.center, d.size_m.x(), d.size_m.y(), z_under, z_top, d.yaw_rad,
                                 d.color, make_label(ElementKind::kDeskTop, d.id)));
    const double inset_x = 0.5 * d.size_m.x() - 0.5 * d.leg_width_m - 0.02;
    const double inset_y = 0.5 * d.size_m.y() - 0.5 * d.leg_width_m - 0.02;
    const double c = std::cos(d.yaw_rad), s = std::sin(d.yaw_rad);
    const Rgb leg_color{70, 70, 75};
    for (int sxn : {-1, 1}) {
      for (int syn : {-1, 1}) {
        const Eigen::Vector2d local(sxn * inset_x, syn * inset_y);
        const Eigen::Vector2d p = d.center + Eigen::Vector2d(c * local.x() - s * local.y(),
                                                             s * local.x() + c * local.y());
        out.boxes.push_back(make_box(p, d.leg_width_m, d.leg_width_m, 0.0, z_under, d.yaw_rad,
                                     leg_color, make_label(ElementKind::kDeskLeg, d.id)));
      }
    }
  }
  for (std::size_t i = 0; i < scene.boxes.size(); ++i) {
    const Box& b = scene.boxes[i];
    out.boxes.push_back(make_box(b.center, b.size_m.x(), b.size_m.y(), b.base_z_m,
                                 b.base_z_m + b.size_m.z(), b.yaw_rad, b.color,
                                 make_label(ElementKind::kBox, static_cast<int>(i))));
  }
  for (std::size_t i = 0; i < scene.chairs.size(); ++i) {
    const Chair& ch = scene.chairs[i];
    const Label label = make_label(ElementKind::kChair, static_cast<int>(i));
    const double c = std::cos(ch.yaw_rad), s = std::sin(ch.yaw_rad);
    auto at = [&](double lx, double ly) {
      return Eigen::Vector2d(ch.center.x() + c * lx - s * ly, ch.center.y() + s * lx + c * ly);
    };
    out.boxes.push_back(make_box(ch.center, 0.45, 0.45, 0.42, 0.47, ch.yaw_rad, ch.color, label));
    out.boxes.push_back(
        make_box(at(-0.21, 0.0), 0.04, 0.45, 0.47, 0.90, ch.yaw_rad, ch.color, label));
    out.boxes.push_back(make_box(ch.center, 0.06, 0.06, 0.0, 0.42, ch.yaw_rad, ch.color, label));
  }
  for (std::size_t i = 0; i < targets.size(); ++i) {
    SpherePrimitive s;
    s.center = targets[i].center;
    s.radius_m = targets[i].radius_m;
    s.color = scene.targets.color;
    s.label = make_label(ElementKind::kTarget, static_cast<int>(i));
    out.spheres.push_back(s);
  }
  return out;
}

void append_person(ScenePrimitives& out, const Eigen::Vector2d& position,
                   const PersonShape& shape) {
  CylinderPrimitive body;
  body.center = position;
  body.radius_m = shape.body_radius_m;
  body.z_min = 0.0;
  body.z_max = shape.body_height_m;
  body.color = shape.clothing;
  body.label = make_label(ElementKind::kPerson, 0);
  out.cylinders.push_back(body);
  SpherePrimitive head;
  head.center =
      Eigen::Vector3d(position.x(), position.y(), shape.body_height_m + shape.head_radius_m);
  head.radius_m = shape.head_radius_m;
  head.color = shape.skin;
  head.label = make_label(ElementKind::kPerson, 0);
  out.spheres.push_back(head);
}

std::vector<std::uint8_t> rasterize_obstacles(const ScenePrimitives& primitives,
                                              const geometry::Grid2& grid, double z_min_m,
                                              double z_max_m, double inflate_m) {
  std::vector<std::uint8_t> mask(grid.size(), 0);
  auto mark_region = [&](const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, auto&& inside) {
    const geometry::Cell a = grid.cell_of(lo), b = grid.cell_of(hi);
    for (int y = std::max(0, a.y); y <= std::min(grid.height - 1, b.y); ++y) {
      for (int x = std::max(0, a.x); x <= std::min(grid.width - 1, b.x); ++x) {
        const geometry::Cell cell{x, y};
        if (inside(grid.center_of(cell))) mask[grid.index(cell)] = 1;
      }
    }
  };
  for (const BoxPrimitive& b : primitives.boxes) {
    if (label_kind(b.label) == ElementKind::kFloor) continue;
    if (b.z_max() < z_min_m || b.z_min() > z_max_m) continue;
    const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
    const double hx = b.half_extents.x(), hy = b.half_extents.y();
    const double rx = std::abs(c) * hx + std::abs(s) * hy + inflate_m;
    const double ry = std::abs(s) * hx + std::abs(c) * hy + inflate_m;
    const Eigen::Vector2d center = b.center.head<2>();
    mark_region(center - Eigen::Vector2d(rx, ry), center + Eigen::Vector2d(rx, ry),
                [&](const Eigen::Vector2d& p) {
                  const Eigen::Vector2d d = p - center;
                  // Distance from p to the rectangle in its own frame.
                  const double lx = std::abs(c * d.x() + s * d.y()) - hx;
                  const double ly = std::abs(-s * d.x() + c * d.y()) - hy;
                  const double ox = std::max(lx, 0.0), oy = std::max(ly, 0.0);
                  return ox * ox + oy * oy <= inflate_m * inflate_m;
                });
  }
  auto mark_disc = [&](const Eigen::Vector2d& center, double r) {
    mark_region(center - Eigen::Vector2d::Constant(r), center + Eigen::Vector2d::Constant(r),
                [&](const Eigen::Vector2d& p) { return (p - center).squaredNorm() <= r * r; });
  };
  for (const SpherePrimitive& s : primitives.spheres) {
    if (s.center.z() + s.radius_m < z_min_m || s.center.z() - s.radius_m > z_max_m) continue;
    mark_disc(s.center.head<2>(), s.radius_m + inflate_m);
  }
  for (const CylinderPrimitive& cyl : primitives.cylinders) {
    if (cyl.z_max < z_min_m || cyl.z_min > z_max_m) continue;
    mark_disc(cyl.center, cyl.radius_m + inflate_m);
  }
  return mask;
}

}  // namespace coseek::sim
