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

Eigen::Vector2d Scene::min_corner() const {
  Eigen::Vector2d m = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  auto add = [&m](const Eigen::Vector2d& p, double pad) {
    m = m.cwiseMin(p - Eigen::Vector2d::Constant(pad));
  };
  for (const Wall& w : walls) {
    add(w.from, w.thickness_m / 2);
    add(w.to, w.thickness_m / 2);
  }
  for (const Desk& d : desks)
    for (const auto& c : d.corners()) add(c, 0);
  for (const Box& b : boxes)
    for (const auto& c : b.corners()) add(c, 0);
  add(robot_start.position(), 0.5);
  add(person_start.position(), 0.5);
  return m;
}

Eigen::Vector2d Scene::max_corner() const {
  Eigen::Vector2d m = Eigen::Vector2d::Constant(-std::numeric_limits<double>::infinity());
  auto add = [&m](const Eigen::Vector2d& p, double pad) {
    m = m.cwiseMax(p + Eigen::Vector2d::Constant(pad));
  };
  for (const Wall& w : walls) {
    add(w.from, w.thickness_m / 2);
    add(w.to, w.thickness_m / 2);
  }
  for (const Desk& d : desks)
    for (const auto& c : d.corners()) add(c, 0);
  for (const Box& b : boxes)
    for (const auto& c : b.corners()) add(c, 0);
  add(robot_start.position(), 0.5);
  add(person_start.position(), 0.5);
  return m;
}

const Desk* Scene::find_desk(int id) const {
  auto it = std::find_if(desks.begin(), desks.end(), [id](const Desk& d) { return d.id == id; });
  return it == desks.end() ? nullptr : &*it;
}

}  // namespace coseek::sim
