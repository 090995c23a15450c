#include "coseek/sim/scene_generator.hpp"

#include <algorithm>
#include <cmath>

#include "coseek/geometry/error.hpp"
#include "coseek/geometry/grid2.hpp"
#include "coseek/geometry/random.hpp"
#include "coseek/sim/primitives.hpp"

namespace coseek::sim {

// ---------------------------------------------------------------------------------------------
// Reachability

std::string ReachabilityReport::message() const {
  if (!start_free) return "robot_start is inside an obstacle inflated by the robot radius";
  std::string m;
  if (!person_reachable) m = "person_start is not reachable from robot_start";
  if (!unreachable_desks.empty()) {
    if (!m.empty()) m += "; ";
    m += unreachable_desks.size() == 1 ? "desk " : "desks ";
    for (std::size_t i = 0; i < unreachable_desks.size(); ++i) {
      m += (i ? ", " : "") + std::to_string(unreachable_desks[i]);
    }
    m += unreachable_desks.size() == 1 ? " has" : " have";
    m += " no viewing spot reachable from robot_start";
  }
  return m.empty() ? "every desk reachable" : m;
}

ReachabilityReport check_desk_reachability(const Scene& scene, const ReachabilityOptions& options) {
  ReachabilityReport report;
  const ScenePrimitives prims = build_primitives(scene, {});
  const double pad = options.view_distance_m + options.robot_radius_m + 1.0;
  const geometry::Grid2 grid = geometry::Grid2::covering(
      scene.min_corner() - Eigen::Vector2d::Constant(pad),
      scene.max_corner() + Eigen::Vector2d::Constant(pad), options.resolution_m);
  const std::vector<std::uint8_t> blocked =
      rasterize_obstacles(prims, grid, options.z_min_m, options.z_max_m, options.robot_radius_m);

  std::vector<std::uint8_t> reached(grid.size(), 0);
  const auto start = grid.cell_in_grid(scene.robot_start.position());
  report.start_free = start && !blocked[grid.index(*start)];
  if (report.start_free) {
    std::vector<std::size_t> stack{grid.index(*start)};
    reached[stack.back()] = 1;
    while (!stack.empty()) {
      const geometry::Cell c = grid.cell_at(stack.back());
      stack.pop_back();
      ++report.reachable_cells;
      const geometry::Cell next[4] = {
          {c.x + 1, c.y}, {c.x - 1, c.y}, {c.x, c.y + 1}, {c.x, c.y - 1}};
      for (const auto& n : next) {
        if (!grid.contains(n)) continue;
        const std::size_t i = grid.index(n);
        if (reached[i] || blocked[i]) continue;
        reached[i] = 1;
        stack.push_back(i);
      }
    }
  }
  report.reachable_area_m2 =
      static_cast<double>(report.reachable_cells) * options.resolution_m * options.resolution_m;
  const auto person = grid.cell_in_grid(scene.person_start.position());
  report.person_reachable = person && reached[grid.index(*person)];

  for (const Desk& d : scene.desks) {
    // Cells within view_distance_m of the top's rectangle (in the desk frame).
    const double c = std::cos(d.yaw_rad), s = std::sin(d.yaw_rad);
    const double hx = 0.5 * d.size_m.x(), hy = 0.5 * d.size_m.y();
    const double reach = options.view_distance_m;
    const double rx = std::abs(c) * hx + std::abs(s) * hy + reach;
    const double ry = std::abs(s) * hx + std::abs(c) * hy + reach;
    const geometry::Cell lo = grid.cell_of(d.center - Eigen::Vector2d(rx, ry));
    const geometry::Cell hi = grid.cell_of(d.center + Eigen::Vector2d(rx, ry));
    bool viewable = false;
    for (int y = std::max(0, lo.y); y <= std::min(grid.height - 1, hi.y) && !viewable; ++y) {
      for (int x = std::max(0, lo.x); x <= std::min(grid.width - 1, hi.x); ++x) {
        const geometry::Cell cell{x, y};
        if (!reached[grid.index(cell)]) continue;
        const Eigen::Vector2d p = grid.center_of(cell) - d.center;
        const double ox = std::max(std::abs(c * p.x() + s * p.y()) - hx, 0.0);
        const double oy = std::max(std::abs(-s * p.x() + c * p.y()) - hy, 0.0);
        if (ox * ox + oy * oy <= reach * reach) {
          viewable = true;
          break;
        }
      }
    }
    if (!viewable) report.unreachable_desks.push_back(d.id);
  }
  return report;
}

}  // namespace coseek::sim
