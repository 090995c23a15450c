#include <algorithm>
#include <cmath>
#include <limits>

#include "coseek/sim/scene.hpp"

namespace coseek::sim {
namespace {
std::array<Eigen::Vector2d, 4> rectangle_corners(const Eigen::Vector2d& center, double sx,
                                                 double sy, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Eigen::Vector2d ax(c * sx / 2, s * sx / 2), ay(-s * sy / 2, c * sy / 2);
  return {center - ax - ay, center + ax - ay, center + ax + ay, center - ax + ay};
}
}  // namespace

std::array<Eigen::Vector2d, 4> Desk::corners() const {
  return rectangle_corners(center, size_m.x(), size_m.y(), yaw_rad);
}

std::array<Eigen::Vector2d, 4> Box::corners() const {
  return rectangle_corners(center, size_m.x(), size_m.y(), yaw_rad);
}

// Visits every point (with a padding radius) that the scene's bounds must contain.
template <typename Visit>
void for_each_extent_point(const Scene& scene, Visit&& visit) {
  for (const Wall& w : scene.walls) {
    visit(w.from, w.thickness_m / 2);
    visit(w.to, w.thickness_m / 2);
  }
  for (const Desk& d : scene.desks)
    for (const auto& c : d.corners()) visit(c, 0.0);
  for (const Box& b : scene.boxes)
    for (const auto& c : b.corners()) visit(c, 0.0);
  visit(scene.robot_start.position(), 0.5);
  visit(scene.person_start.position(), 0.5);
}

Eigen::Vector2d Scene::min_corner() const {
  Eigen::Vector2d m = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  for_each_extent_point(*this, [&m](const Eigen::Vector2d& p, double pad) {
    m = m.cwiseMin(p - Eigen::Vector2d::Constant(pad));
  });
  return m;
}

Eigen::Vector2d Scene::max_corner() const {
  Eigen::Vector2d m = Eigen::Vector2d::Constant(-std::numeric_limits<double>::infinity());
  for_each_extent_point(*this, [&m](const Eigen::Vector2d& p, double pad) {
    m = m.cwiseMax(p + Eigen::Vector2d::Constant(pad));
  });
  return m;
}

const Desk* Scene::find_desk(int id) const {
  auto it = std::find_if(desks.begin(), desks.end(), [id](const Desk& d) { return d.id == id; });
  return it == desks.end() ? nullptr : &*it;
}

}  // namespace coseek::sim
