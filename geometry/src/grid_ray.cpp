// Supercover traversal of a segment over grid cells (Amanatides-Woo with corner crossings).

#include "coseek/geometry/grid_ray.hpp"

#include <cmath>
#include <cstdlib>
#include <limits>

#include "coseek/geometry/error.hpp"

namespace coseek::geometry {

std::vector<Cell> cells_on_segment(const Grid2& grid, const Eigen::Vector2d& a,
                                   const Eigen::Vector2d& b) {
  std::vector<Cell> out;
  Cell c = grid.cell_of(a);
  const Cell end = grid.cell_of(b);
  out.push_back(c);
  const double dx = b.x() - a.x(), dy = b.y() - a.y();
  const int step_x = dx > 0 ? 1 : (dx < 0 ? -1 : 0);
  const int step_y = dy > 0 ? 1 : (dy < 0 ? -1 : 0);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double res = grid.resolution;
  // Parameter t in [0, 1] along the segment where the next x / y cell boundary is crossed.
  double t_max_x = kInf, t_max_y = kInf, t_delta_x = kInf, t_delta_y = kInf;
  if (step_x != 0) {
    const double bx = grid.origin_x + (c.x + (step_x > 0 ? 1 : 0)) * res;
    t_max_x = (bx - a.x()) / dx;
    t_delta_x = res / std::abs(dx);
  }
  if (step_y != 0) {
    const double by = grid.origin_y + (c.y + (step_y > 0 ? 1 : 0)) * res;
    t_max_y = (by - a.y()) / dy;
    t_delta_y = res / std::abs(dy);
  }
  const int max_steps = std::abs(end.x - c.x) + std::abs(end.y - c.y) + 2;
  constexpr double kTie = 1e-9;
  for (int k = 0; k < max_steps && c != end; ++k) {
    const double t_next = std::min(t_max_x, t_max_y);
    if (t_next > 1.0 + kTie) break;
    if (std::abs(t_max_x - t_max_y) <= kTie * std::max(1.0, t_next)) {
      // Through a corner: both side cells are touched.
      out.push_back({c.x + step_x, c.y});
      out.push_back({c.x, c.y + step_y});
      c.x += step_x;
      c.y += step_y;
      t_max_x += t_delta_x;
      t_max_y += t_delta_y;
    } else if (t_max_x < t_max_y) {
      c.x += step_x;
      t_max_x += t_delta_x;
    } else {
      c.y += step_y;
      t_max_y += t_delta_y;
    }
    out.push_back(c);
  }
  if (out.back() != end) out.push_back(end);
  return out;
}

bool line_of_sight(const Grid2& grid, const std::vector<Occupancy>& occupancy,
                   const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                   const LineOfSightOptions& options) {
  if (occupancy.size() != grid.size()) {
    throw Error("line of sight: occupancy size does not match the grid");
  }
  for (const Cell& c : cells_on_segment(grid, a, b)) {
    if (!grid.contains(c)) return false;
    const Occupancy o = occupancy[grid.index(c)];
    if (o == Occupancy::kOccupied) return false;
    if (o == Occupancy::kUnknown && options.unknown_blocks) return false;
  }
  return true;
}

}  // namespace coseek::geometry
