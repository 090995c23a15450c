#pragma once
// Segments on a Grid2: the cells a segment passes through (a supercover: where the segment
// crosses exactly at a cell corner, both side cells count) and line of sight on an occupancy grid.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/grid2.hpp"
#include "coseek/geometry/travel_time_field.hpp"

namespace coseek::geometry {

// Cells touched by the segment a-b, in order from a's cell to b's cell; cells outside the grid
// are included (check with Grid2::contains).
[[nodiscard]] std::vector<Cell> cells_on_segment(const Grid2& grid, const Eigen::Vector2d& a,
                                                 const Eigen::Vector2d& b);

// The cells of cells_on_segment(grid, a, b), in the same order, handed to `visit` (a callable
// taking a Cell, returning false to stop) without building an array: planners cast thousands of
// rays. Returns false when `visit` stopped the walk.
template <class Visit>
bool walk_segment(const Grid2& grid, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                  Visit&& visit) {
  Cell c = grid.cell_of(a);
  const Cell end = grid.cell_of(b);
  if (!visit(c)) return false;
  Cell last = c;
  const double dx = b.x() - a.x(), dy = b.y() - a.y();
  const int step_x = dx > 0 ? 1 : (dx < 0 ? -1 : 0);
  const int step_y = dy > 0 ? 1 : (dy < 0 ? -1 : 0);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double res = grid.resolution;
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
      if (!visit(Cell{c.x + step_x, c.y})) return false;
      if (!visit(Cell{c.x, c.y + step_y})) return false;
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
    if (!visit(c)) return false;
    last = c;
  }
  if (last != end && !visit(end)) return false;
  return true;
}

struct LineOfSightOptions {
  bool unknown_blocks = true;  // unknown cells block the view (else only occupied cells do)
};

// True when every cell the segment a-b touches is inside the grid and free (or unknown, by
// option). The cells of a and b themselves are checked too.
[[nodiscard]] bool line_of_sight(const Grid2& grid, const std::vector<Occupancy>& occupancy,
                                 const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                 const LineOfSightOptions& options = {});

}  // namespace coseek::geometry
