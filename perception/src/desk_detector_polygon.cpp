#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include <CGAL/Simple_cartesian.h>
#include <CGAL/convex_hull_2.h>
#include <CGAL/min_quadrilateral_2.h>

#include "coseek/geometry/pointing.hpp"
#include "desk_polygon.hpp"

namespace coseek::perception {

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_2;
}  // namespace

bool near_polygon(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p,
                  double distance_m) {
  return geometry::point_in_polygon(polygon, p) ||
         geometry::distance_to_outline(polygon, p) <= distance_m + 1e-9;
}

RegionPolygon fit_region_polygon(const geometry::Grid2& grid,
                                 const std::vector<std::uint32_t>& cells, double min_fill) {
  RegionPolygon out;
  if (cells.empty()) return out;
  // The hull of the cell squares is the hull of each row's outermost corners. Cell units, relative
  // to the region's first row and column (small, exact numbers).
  std::vector<int> row_min, row_max;
  int y0 = std::numeric_limits<int>::max(), y1 = std::numeric_limits<int>::min();
  int x_ref = std::numeric_limits<int>::max();
  for (std::uint32_t i : cells) {
    const geometry::Cell c = grid.cell_at(i);
    y0 = std::min(y0, c.y);
    y1 = std::max(y1, c.y);
    x_ref = std::min(x_ref, c.x);
  }
  row_min.assign(y1 - y0 + 1, std::numeric_limits<int>::max());
  row_max.assign(y1 - y0 + 1, std::numeric_limits<int>::min());
  for (std::uint32_t i : cells) {
    const geometry::Cell c = grid.cell_at(i);
    row_min[c.y - y0] = std::min(row_min[c.y - y0], c.x - x_ref);
    row_max[c.y - y0] = std::max(row_max[c.y - y0], c.x - x_ref);
  }
  // Cell centres: the true edge lies within half a cell of the outermost centre, so their hull
  // is the unbiased outline (a cell is occupied when any surface point falls into it).
  std::vector<Point> centres;
  for (int r = 0; r <= y1 - y0; ++r) {
    if (row_min[r] > row_max[r]) continue;
    centres.emplace_back(row_min[r] + 0.5, r + 0.5);
    if (row_max[r] != row_min[r]) centres.emplace_back(row_max[r] + 0.5, r + 0.5);
  }
  std::vector<Point> hull;
  CGAL::convex_hull_2(centres.begin(), centres.end(), std::back_inserter(hull));
  if (hull.size() < 3) return out;  // a line of cells: no outline
  const double res = grid.resolution;
  const double ox = grid.origin_x + x_ref * res, oy = grid.origin_y + y0 * res;
  auto to_world = [&](const Point& p) {
    return Eigen::Vector2d(ox + p.x() * res, oy + p.y() * res);
  };
  std::vector<Point> rect;
  CGAL::min_rectangle_2(hull.begin(), hull.end(), std::back_inserter(rect));
  std::vector<Eigen::Vector2d> rect_world;
  for (const Point& p : rect) rect_world.push_back(to_world(p));
  if (rect_world.size() != 4) return out;
  const double side_a = (rect_world[1] - rect_world[0]).norm();
  const double side_b = (rect_world[2] - rect_world[1]).norm();
  // Extent of the cells themselves: half a cell beyond the centres on every side.
  out.width_m = std::min(side_a, side_b) + res;
  out.length_m = std::max(side_a, side_b) + res;
  const double region_area = static_cast<double>(cells.size()) * res * res;
  out.fill = region_area / (out.width_m * out.length_m);
  if (out.fill >= min_fill) {
    out.polygon = std::move(rect_world);
    out.rectangle = true;
  } else {
    for (const Point& p : hull) out.polygon.push_back(to_world(p));
  }
  if (geometry::signed_area(out.polygon) < 0.0)
    std::reverse(out.polygon.begin(), out.polygon.end());
  out.area_m2 = std::abs(geometry::signed_area(out.polygon));
  return out;
}

void rasterize_polygon(const geometry::Grid2& grid, const std::vector<Eigen::Vector2d>& polygon,
                       const std::function<void(const geometry::Cell&)>& fn) {
  if (polygon.size() < 3 || grid.size() == 0) return;
  Eigen::Vector2d lo = polygon.front(), hi = polygon.front();
  for (const Eigen::Vector2d& p : polygon) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const geometry::Cell a = grid.cell_of(lo), b = grid.cell_of(hi);
  const int x0 = std::max(0, a.x), y0 = std::max(0, a.y);
  const int x1 = std::min(grid.width - 1, b.x), y1 = std::min(grid.height - 1, b.y);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      if (geometry::point_in_polygon(polygon, grid.center_of({x, y}))) fn({x, y});
    }
  }
}

}  // namespace coseek::perception
