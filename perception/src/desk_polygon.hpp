#pragma once
// Polygons of slice regions (CGAL convex hull and minimum-area rectangle) and their rasterisation.

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/grid2.hpp"

namespace coseek::perception {

struct RegionPolygon {
  std::vector<Eigen::Vector2d> polygon;  // counter-clockwise, world metres
  double area_m2 = 0.0;                  // of the polygon
  bool rectangle = false;                // the oriented rectangle (else the convex hull)
  // The cells' minimum-area rectangle (extent of the cell squares) and how much of it they fill.
  double width_m = 0.0, length_m = 0.0, fill = 0.0;
};

// The polygon of a region given by its cells (Grid2 indices), through the cell centres: their
// minimum-area enclosing rectangle when the cells fill at least `min_fill` of it (measured on the
// cell squares), else their convex hull. Empty when the centres are collinear.
[[nodiscard]] RegionPolygon fit_region_polygon(const geometry::Grid2& grid,
                                               const std::vector<std::uint32_t>& cells,
                                               double min_fill);

// Calls `fn` for every cell of `grid` whose centre lies inside `polygon`.
void rasterize_polygon(const geometry::Grid2& grid, const std::vector<Eigen::Vector2d>& polygon,
                       const std::function<void(const geometry::Cell&)>& fn);

// True when p lies inside the polygon or within distance_m of its boundary.
[[nodiscard]] bool near_polygon(const std::vector<Eigen::Vector2d>& polygon,
                                const Eigen::Vector2d& p, double distance_m);

}  // namespace coseek::perception
