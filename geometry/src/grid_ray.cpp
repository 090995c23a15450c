// Supercover traversal of a segment over grid cells (Amanatides-Woo with corner crossings).

#include "coseek/geometry/grid_ray.hpp"

#include <cmath>
#include <cstdlib>
#include <limits>

#include "coseek/core/error.hpp"

namespace coseek::geometry {

std::vector<Cell> cells_on_segment(const Grid2& grid, const Eigen::Vector2d& a,
                                   const Eigen::Vector2d& b) {
  std::vector<Cell> out;
  walk_segment(grid, a, b, [&](const Cell& c) {
    out.push_back(c);
    return true;
  });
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
