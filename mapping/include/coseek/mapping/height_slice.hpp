#pragma once
// The voxel map sliced at desk height (thesis 3.1.2): a 2D grid, aligned with the occupancy grid,
// whose cells say whether any voxel of their columns within a height band is occupied, or whether
// the whole band is still unknown. Like octomap_server's occupancy_min_z / occupancy_max_z, a
// voxel belongs to the band when its centre height lies in [min_z_m, max_z_m], and to the cell
// containing its centre. Updated incrementally from VoxelMap::last_changes().

#include <cstddef>
#include <cstdint>
#include <vector>

#include <octomap/OcTree.h>

#include "coseek/geometry/grid2.hpp"
#include "coseek/mapping/voxel_map.hpp"

namespace coseek::mapping {

struct HeightSliceOptions {
  double min_z_m = 0.55;
  double max_z_m = 0.90;
};

class HeightSlice {
 public:
  // `voxel_resolution_m` is the voxel map's resolution; the grid may use another one.
  HeightSlice(const geometry::Grid2& grid, double voxel_resolution_m,
              const HeightSliceOptions& options = {});

  // Applies the state changes of one integration. Returns the number of cells whose state
  // changed (listed by last_changed_cells()).
  std::size_t update(const std::vector<VoxelChange>& changes);
  // Recomputes every cell from the tree's leaves (after loading a map, or as a reference).
  void recompute(const octomap::OcTree& tree);
  // Follows the occupancy grid when it grows: takes the new grid and recomputes from the tree
  // (columns outside the old grid were never counted).
  void set_grid(const geometry::Grid2& grid, const octomap::OcTree& tree);

  // kOccupied: some band voxel occupied; kFree: band partly or fully observed, none occupied;
  // kUnknown: no band voxel observed yet.
  [[nodiscard]] VoxelState state(const geometry::Cell& c) const;
  [[nodiscard]] bool occupied(const geometry::Cell& c) const {
    return state(c) == VoxelState::kOccupied;
  }
  [[nodiscard]] bool unknown(const geometry::Cell& c) const {
    return state(c) == VoxelState::kUnknown;
  }
  // Band voxels of the cell that are occupied / observed (free or occupied).
  [[nodiscard]] int occupied_voxels(const geometry::Cell& c) const {
    return occupied_[grid_.index(c)];
  }
  [[nodiscard]] int observed_voxels(const geometry::Cell& c) const {
    return observed_[grid_.index(c)];
  }
  // Row-major (Grid2 index) occupied mask: 1 where occupied, else 0.
  [[nodiscard]] std::vector<std::uint8_t> occupied_mask() const;
  [[nodiscard]] const std::vector<geometry::Cell>& last_changed_cells() const { return changed_; }

  [[nodiscard]] const geometry::Grid2& grid() const { return grid_; }
  [[nodiscard]] const HeightSliceOptions& options() const { return options_; }
  // Key heights (OcTreeKey z) of the band's lowest and highest voxel layers.
  [[nodiscard]] int band_key_min() const { return kz_min_; }
  [[nodiscard]] int band_key_max() const { return kz_max_; }

 private:
  // The grid cell of voxel column (kx, ky); false when outside the grid.
  [[nodiscard]] bool cell_of_column(int kx, int ky, std::size_t& index) const;

  geometry::Grid2 grid_;
  double res_;
  HeightSliceOptions options_;
  int kz_min_ = 0;
  int kz_max_ = -1;
  std::vector<std::int32_t> occupied_;
  std::vector<std::int32_t> observed_;
  std::vector<geometry::Cell> changed_;
  std::vector<std::uint8_t> touched_;
};

}  // namespace coseek::mapping
