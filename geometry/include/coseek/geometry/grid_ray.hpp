#pragma once
// Segments on a Grid2: the cells a segment passes through (a supercover: where the segment
// crosses exactly at a cell corner, both side cells count) and line of sight on an occupancy grid.

#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/grid2.hpp"
#include "coseek/geometry/travel_time_field.hpp"

namespace coseek::geometry {

// Cells touched by the segment a-b, in order from a's cell to b's cell; cells outside the grid
// are included (check with Grid2::contains).
[[nodiscard]] std::vector<Cell> cells_on_segment(const Grid2& grid, const Eigen::Vector2d& a,
                                                 const Eigen::Vector2d& b);

struct LineOfSightOptions {
  bool unknown_blocks = true;  // unknown cells block the view (else only occupied cells do)
};

// True when every cell the segment a-b touches is inside the grid and free (or unknown, by
// option). The cells of a and b themselves are checked too.
[[nodiscard]] bool line_of_sight(const Grid2& grid, const std::vector<Occupancy>& occupancy,
                                 const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                 const LineOfSightOptions& options = {});

}  // namespace coseek::geometry
