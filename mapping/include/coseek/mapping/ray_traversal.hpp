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

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>

#include <Eigen/Core>

#include "coseek/geometry/grid2.hpp"

namespace coseek::mapping {

// The state of one traversal, in integer arithmetic: positions are taken in cell units relative
// to the grid origin and quantised to 1 / kRayFixedOne of a cell, so that every step decision
// (which boundary, x or y, the segment crosses next; x first on ties) is an exact integer
// comparison. Decisions can differ from the real segment's only where it passes within about
// 1e-6 cell of a grid corner.
inline constexpr std::int64_t kRayFixedOne = std::int64_t{1} << 20;

struct RayWalk {
  geometry::Cell start, end;   // cells of the two end points
  int left_x = 0, left_y = 0;  // steps to take on each axis
  int step_x = 0, step_y = 0;  // +1 / -1 (0 when no step on that axis)
  // Decision term: step in x while e >= 0 (and x has steps left); an x step subtracts de_x, a y
  // step adds de_y.
  std::int64_t e = 0, de_x = 0, de_y = 0;
};

// Prepares the traversal from `from` to `to` (world metres). Returns false for a segment of more
// than 2^20 cells on an axis (or a non-finite one), which the integer form does not cover.
inline bool make_ray_walk(const geometry::Grid2& grid, const Eigen::Vector2d& from,
                          const Eigen::Vector2d& to, RayWalk& w) {
  const double inv_res = 1.0 / grid.resolution;
  const double ux = (from.x() - grid.origin_x) * inv_res;
  const double uy = (from.y() - grid.origin_y) * inv_res;
  const double vx = (to.x() - grid.origin_x) * inv_res;
  const double vy = (to.y() - grid.origin_y) * inv_res;
  constexpr double kLimit = 1 << 30;
  if (!(std::abs(ux) < kLimit && std::abs(uy) < kLimit && std::abs(vx) < kLimit &&
        std::abs(vy) < kLimit)) {
    return false;
  }
  const double fx = std::floor(ux), fy = std::floor(uy);
  w.start = {static_cast<int>(fx), static_cast<int>(fy)};
  w.end = {static_cast<int>(std::floor(vx)), static_cast<int>(std::floor(vy))};
  const long long cells_x = static_cast<long long>(w.end.x) - w.start.x;
  const long long cells_y = static_cast<long long>(w.end.y) - w.start.y;
  constexpr long long kMaxCells = 1 << 20;
  if (cells_x > kMaxCells || cells_x < -kMaxCells || cells_y > kMaxCells || cells_y < -kMaxCells) {
    return false;
  }
  constexpr std::int64_t q = kRayFixedOne;
  // Quantised positions relative to the start cell's lower-left corner, each kept inside its
  // cell (so the walk ends in `end` exactly).
  auto quantise = [](double rel, long long cell) -> std::int64_t {
    const auto v = static_cast<std::int64_t>(std::floor(rel * static_cast<double>(q)));
    const std::int64_t lo = static_cast<std::int64_t>(cell) * q;
    return std::min(std::max(v, lo), lo + q - 1);
  };
  const std::int64_t ax0 = quantise(ux - fx, 0), ay0 = quantise(uy - fy, 0);
  const std::int64_t bx = quantise(vx - fx, cells_x), by = quantise(vy - fy, cells_y);
  const std::int64_t adx = bx > ax0 ? bx - ax0 : ax0 - bx;
  const std::int64_t ady = by > ay0 ? by - ay0 : ay0 - by;
  w.step_x = cells_x > 0 ? 1 : (cells_x < 0 ? -1 : 0);
  w.step_y = cells_y > 0 ? 1 : (cells_y < 0 ? -1 : 0);
  w.left_x = static_cast<int>(cells_x < 0 ? -cells_x : cells_x);
  w.left_y = static_cast<int>(cells_y < 0 ? -cells_y : cells_y);
  // Distances to the first boundary crossed on each axis; t_x = dist_x / adx, t_y = dist_y /
  // ady, and t_x <= t_y  <=>  dist_y * adx - dist_x * ady >= 0.
  const std::int64_t dist_x = w.step_x > 0 ? q - ax0 : ax0;
  const std::int64_t dist_y = w.step_y > 0 ? q - ay0 : ay0;
  w.e = dist_y * adx - dist_x * ady;
  w.de_x = q * ady;
  w.de_y = q * adx;
  return true;
}

namespace detail {

// The same traversal in floating point (t_max / t_delta), for segments beyond make_ray_walk.
template <typename Visitor>
int traverse_ray_float(const geometry::Grid2& grid, const Eigen::Vector2d& from,
                       const Eigen::Vector2d& to, Visitor&& visit) {
  const double inv_res = 1.0 / grid.resolution;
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
  double t_max_x = kInf, t_max_y = kInf, t_delta_x = kInf, t_delta_y = kInf;
  if (step_x != 0) {
    t_delta_x = 1.0 / std::abs(dx);
    t_max_x = (step_x > 0 ? (x + 1 - ux) : (ux - x)) * t_delta_x;
  }
  if (step_y != 0) {
    t_delta_y = 1.0 / std::abs(dy);
    t_max_y = (step_y > 0 ? (y + 1 - uy) : (uy - y)) * t_delta_y;
  }
  int visited = 1;
  if (!visit(geometry::Cell{x, y})) return visited;
  while (left_x + left_y > 0) {
    if (left_y == 0 || (left_x > 0 && t_max_x <= t_max_y)) {
      x += step_x;
      t_max_x += t_delta_x;
      --left_x;
    } else {
      y += step_y;
      t_max_y += t_delta_y;
      --left_y;
    }
    ++visited;
    if (!visit(geometry::Cell{x, y})) break;
  }
  return visited;
}

}  // namespace detail

// visit(const geometry::Cell&) -> bool (true to continue). Returns the number of cells visited.
template <typename Visitor>
int traverse_ray(const geometry::Grid2& grid, const Eigen::Vector2d& from,
                 const Eigen::Vector2d& to, Visitor&& visit) {
  RayWalk w;
  if (!make_ray_walk(grid, from, to, w)) return detail::traverse_ray_float(grid, from, to, visit);
  int x = w.start.x, y = w.start.y;
  int visited = 1;
  if (!visit(geometry::Cell{x, y})) return visited;
  while (w.left_x + w.left_y > 0) {
    // Step in x on ties (a corner crossing), unless x has no steps left.
    if (w.left_y == 0 || (w.left_x > 0 && w.e >= 0)) {
      x += w.step_x;
      w.e -= w.de_x;
      --w.left_x;
    } else {
      y += w.step_y;
      w.e += w.de_y;
      --w.left_y;
    }
    ++visited;
    if (!visit(geometry::Cell{x, y})) break;
  }
  return visited;
}

}  // namespace coseek::mapping
