#pragma once
// A 2D grid over the plane: origin (world coordinates of the lower-left corner of cell (0, 0)),
// resolution (m per cell) and size in cells. Cell (ix, iy) covers
// [origin_x + ix*res, origin_x + (ix+1)*res) x [origin_y + iy*res, ...). Row-major storage:
// index = iy * width + ix (iy grows with world y).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>

#include <Eigen/Core>

namespace coseek::geometry {

struct Cell {
  int x = 0;
  int y = 0;
  friend bool operator==(const Cell& a, const Cell& b) { return a.x == b.x && a.y == b.y; }
  friend bool operator!=(const Cell& a, const Cell& b) { return !(a == b); }
};

struct Grid2 {
  double origin_x = 0.0;
  double origin_y = 0.0;
  double resolution = 0.05;
  int width = 0;
  int height = 0;

  // The grid that covers [min, max] (inclusive) at the given resolution.
  [[nodiscard]] static Grid2 covering(const Eigen::Vector2d& min, const Eigen::Vector2d& max,
                                      double resolution) {
    Grid2 g;
    g.resolution = resolution;
    g.origin_x = std::floor(min.x() / resolution) * resolution;
    g.origin_y = std::floor(min.y() / resolution) * resolution;
    g.width = static_cast<int>(std::ceil((max.x() - g.origin_x) / resolution));
    g.height = static_cast<int>(std::ceil((max.y() - g.origin_y) / resolution));
    if (g.width < 1) g.width = 1;
    if (g.height < 1) g.height = 1;
    return g;
  }

  [[nodiscard]] std::size_t size() const {
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  }
  [[nodiscard]] bool contains(const Cell& c) const {
    return c.x >= 0 && c.y >= 0 && c.x < width && c.y < height;
  }
  [[nodiscard]] std::size_t index(const Cell& c) const {
    return static_cast<std::size_t>(c.y) * static_cast<std::size_t>(width) +
           static_cast<std::size_t>(c.x);
  }
  [[nodiscard]] Cell cell_at(std::size_t index) const {
    return {static_cast<int>(index % static_cast<std::size_t>(width)),
            static_cast<int>(index / static_cast<std::size_t>(width))};
  }
  // The cell containing a world point (may lie outside the grid; check with contains()).
  [[nodiscard]] Cell cell_of(const Eigen::Vector2d& p) const {
    return {static_cast<int>(std::floor((p.x() - origin_x) / resolution)),
            static_cast<int>(std::floor((p.y() - origin_y) / resolution))};
  }
  [[nodiscard]] std::optional<Cell> cell_in_grid(const Eigen::Vector2d& p) const {
    const Cell c = cell_of(p);
    if (!contains(c)) return std::nullopt;
    return c;
  }
  // World coordinates of a cell's centre.
  [[nodiscard]] Eigen::Vector2d center_of(const Cell& c) const {
    return {origin_x + (c.x + 0.5) * resolution, origin_y + (c.y + 0.5) * resolution};
  }
  [[nodiscard]] Eigen::Vector2d min_corner() const { return {origin_x, origin_y}; }
  [[nodiscard]] Eigen::Vector2d max_corner() const {
    return {origin_x + width * resolution, origin_y + height * resolution};
  }
  friend bool operator==(const Grid2& a, const Grid2& b) {
    return a.origin_x == b.origin_x && a.origin_y == b.origin_y && a.resolution == b.resolution &&
           a.width == b.width && a.height == b.height;
  }
};

}  // namespace coseek::geometry
