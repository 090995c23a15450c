#pragma once
// The OcTree's voxel columns over a 2D grid: which grid cell a column (x, y key) falls in, and a
// walk over the leaves between two key heights, column by column. The height slice and the desk
// detector count voxels per grid cell this way.

#include <algorithm>
#include <cstddef>

#include <octomap/OcTree.h>

#include "coseek/geometry/grid2.hpp"

namespace coseek::mapping {

inline constexpr int kOcTreeKeyOffset = 32768;  // key of the voxel whose lower corner is at 0
inline constexpr int kOcTreeDepth = 16;

// The cell of `grid` holding the centre of column (kx, ky) of voxels of size `res`; false when
// the centre lies outside the grid.
inline bool column_cell(const geometry::Grid2& grid, double res, int kx, int ky,
                        std::size_t& index) {
  const Eigen::Vector2d centre((kx - kOcTreeKeyOffset + 0.5) * res,
                               (ky - kOcTreeKeyOffset + 0.5) * res);
  const geometry::Cell c = grid.cell_of(centre);
  if (!grid.contains(c)) return false;
  index = grid.index(c);
  return true;
}

// Every leaf of `tree` (voxels of size `res`, the tree's resolution) with voxels in key heights
// kz_lo..kz_hi over `grid`: fn(index, kz_from, kz_to, occupied) once per column of the leaf whose
// centre lies in the grid, with the leaf's key heights clipped to kz_lo..kz_hi (never empty).
template <class Fn>
void for_each_leaf_column(const octomap::OcTree& tree, const geometry::Grid2& grid, double res,
                          int kz_lo, int kz_hi, Fn&& fn) {
  if (tree.getRoot() == nullptr || kz_hi < kz_lo) return;
  const Eigen::Vector2d lo = grid.min_corner();
  const Eigen::Vector2d hi = grid.max_corner();
  const octomap::point3d bbx_min(static_cast<float>(lo.x()), static_cast<float>(lo.y()),
                                 static_cast<float>((kz_lo - kOcTreeKeyOffset + 0.5) * res));
  const octomap::point3d bbx_max(static_cast<float>(hi.x()), static_cast<float>(hi.y()),
                                 static_cast<float>((kz_hi - kOcTreeKeyOffset + 0.5) * res));
  // Columns beyond the grid (with one key of margin) cannot map into it.
  const int kx_lo = tree.coordToKey(lo.x()) - 1, kx_hi = tree.coordToKey(hi.x()) + 1;
  const int ky_lo = tree.coordToKey(lo.y()) - 1, ky_hi = tree.coordToKey(hi.y()) + 1;
  for (auto it = tree.begin_leafs_bbx(bbx_min, bbx_max), end = tree.end_leafs_bbx(); it != end;
       ++it) {
    // The leaf covers 2^(16 - depth) keys per axis starting at its lowest key.
    const int span = 1 << (kOcTreeDepth - static_cast<int>(it.getDepth()));
    const double half = 0.5 * it.getSize();
    const int kx0 = tree.coordToKey(it.getX() - half + 0.5 * res);
    const int ky0 = tree.coordToKey(it.getY() - half + 0.5 * res);
    const int kz0 = tree.coordToKey(it.getZ() - half + 0.5 * res);
    const int z_from = std::max(kz0, kz_lo);
    const int z_to = std::min(kz0 + span - 1, kz_hi);
    if (z_from > z_to) continue;
    const bool occ = tree.isNodeOccupied(*it);
    const int kx_to = std::min(kx0 + span - 1, kx_hi);
    const int ky_to = std::min(ky0 + span - 1, ky_hi);
    for (int kx = std::max(kx0, kx_lo); kx <= kx_to; ++kx) {
      for (int ky = std::max(ky0, ky_lo); ky <= ky_to; ++ky) {
        std::size_t i = 0;
        if (column_cell(grid, res, kx, ky, i)) fn(i, z_from, z_to, occ);
      }
    }
  }
}

}  // namespace coseek::mapping
