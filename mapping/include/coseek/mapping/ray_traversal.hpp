#pragma once
// Exact grid traversal of a segment (Amanatides & Woo, "A fast voxel traversal algorithm", 1987).
//
// Visits, in order, every cell whose interior the segment from `from` to `to` (world metres)
// passes through, starting with the cell containing `from` and ending with the cell containing
// `to` (cells as geometry::Grid2::cell_of: a point on a cell boundary belongs to the cell above /
// to the right). Deterministic special cases: a segment running exactly along a grid line stays
// in the cells on the upper / right side of it; a segment passing exactly through a grid corner
// steps in x first, then y (visiting one of the two side cells). The number of steps is fixed
// from the end cells, so the last cell visited is always cell_of(to) despite rounding.
// Cells may lie outside the grid; the visitor decides (return false to stop early).

#include <cmath>
#include <cstdlib>
#include <limits>

#include <Eigen/Core>

#include "coseek/geometry/grid2.hpp"

namespace coseek::mapping {

// visit(const geometry::Cell&) -> bool (true to continue). Returns the number of cells visited.
template <typename Visitor>
int traverse_ray(const geometry::Grid2& grid, const Eigen::Vector2d& from,
                 const Eigen::Vector2d& to, Visitor&& visit) {
  const double inv_res = 1.0 / grid.resolution;
  // Positions in cell units relative to the grid origin.
  const double ux = (from.x() - grid.origin_x) * inv_res;
  const double uy = (from.y() - grid.origin_y) * inv_res;
  const double vx = (to.x() - grid.origin_x) * inv_res;
  const double vy = (to.y() - grid.origin_y) * inv_res;
  int x = static_cast<int>(std::floor(ux));
  int y = static_cast<int>(std::floor(uy));
  const int end_x = static_cast<int>(std::floor(vx));
  const int end_y = static_cast<int>(std::floor(vy));
  const double dx = vx - ux, dy = vy - uy;
  const int step_x = end_x > x ? 1 : (end_x < x ? -1 : 0);
  const int step_y = end_y > y ? 1 : (end_y < y ? -1 : 0);
  int left_x = std::abs(end_x - x);
  int left_y = std::abs(end_y - y);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // Parameter t in [0, 1] along the segment at the next x / y boundary. Each is computed afresh
  // from the boundary's coordinate (never accumulated), so t at a given boundary does not depend
  // on how the traversal got there: one can jump ahead (OccupancyGrid does) and stay exact.
  const double inv_dx = step_x != 0 ? 1.0 / dx : 0.0, inv_dy = step_y != 0 ? 1.0 / dy : 0.0;
  double bound_x = x + (step_x > 0 ? 1 : 0), bound_y = y + (step_y > 0 ? 1 : 0);
  double t_max_x = step_x != 0 ? (bound_x - ux) * inv_dx : kInf;
  double t_max_y = step_y != 0 ? (bound_y - uy) * inv_dy : kInf;
  int visited = 1;
  if (!visit(geometry::Cell{x, y})) return visited;
  while (left_x + left_y > 0) {
    // Step in x on ties (a corner crossing), unless x has no steps left.
    if (left_y == 0 || (left_x > 0 && t_max_x <= t_max_y)) {
      x += step_x;
      bound_x += step_x;
      t_max_x = (bound_x - ux) * inv_dx;
      --left_x;
    } else {
      y += step_y;
      bound_y += step_y;
      t_max_y = (bound_y - uy) * inv_dy;
      --left_y;
    }
    ++visited;
    if (!visit(geometry::Cell{x, y})) break;
  }
  return visited;
}

}  // namespace coseek::mapping
