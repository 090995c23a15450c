#include "coseek/mapping/height_slice.hpp"

#include <algorithm>
#include <cmath>

#include "coseek/core/error.hpp"
#include "coseek/mapping/octree_columns.hpp"

namespace coseek::mapping {

HeightSlice::HeightSlice(const geometry::Grid2& grid, double voxel_resolution_m,
                         const HeightSliceOptions& options)
    : grid_(grid), res_(voxel_resolution_m), options_(options) {
  if (!(res_ > 0.0)) throw Error("height slice: voxel resolution must be positive");
  if (!(options.max_z_m >= options.min_z_m)) {
    throw Error("height slice: max_z_m must not be below min_z_m");
  }
  // Voxel centre height (k - offset + 0.5) * res within [min_z, max_z].
  kz_min_ = static_cast<int>(std::ceil(options.min_z_m / res_ - 0.5 - 1e-9)) + kOcTreeKeyOffset;
  kz_max_ = static_cast<int>(std::floor(options.max_z_m / res_ - 0.5 + 1e-9)) + kOcTreeKeyOffset;
  occupied_.assign(grid_.size(), 0);
  observed_.assign(grid_.size(), 0);
  touched_.assign(grid_.size(), 0);
}

bool HeightSlice::cell_of_column(int kx, int ky, std::size_t& index) const {
  return column_cell(grid_, res_, kx, ky, index);
}

VoxelState HeightSlice::state(const geometry::Cell& c) const {
  const std::size_t i = grid_.index(c);
  if (occupied_[i] > 0) return VoxelState::kOccupied;
  return observed_[i] > 0 ? VoxelState::kFree : VoxelState::kUnknown;
}

std::size_t HeightSlice::update(const std::vector<VoxelChange>& changes) {
  changed_.clear();
  // Cells touched in this update with their state before it.
  struct Touched {
    std::size_t index;
    VoxelState before;
  };
  std::vector<Touched> touched;
  for (const VoxelChange& ch : changes) {
    const int kz = ch.key[2];
    if (kz < kz_min_ || kz > kz_max_) continue;
    std::size_t i = 0;
    if (!cell_of_column(ch.key[0], ch.key[1], i)) continue;
    if (!touched_[i]) {
      touched_[i] = 1;
      touched.push_back({i, state(grid_.cell_at(i))});
    }
    occupied_[i] += (ch.after == VoxelState::kOccupied) - (ch.before == VoxelState::kOccupied);
    observed_[i] += (ch.after != VoxelState::kUnknown) - (ch.before != VoxelState::kUnknown);
  }
  for (const Touched& t : touched) {
    touched_[t.index] = 0;
    const geometry::Cell c = grid_.cell_at(t.index);
    if (state(c) != t.before) changed_.push_back(c);
  }
  return changed_.size();
}

void HeightSlice::recompute(const octomap::OcTree& tree) {
  std::fill(occupied_.begin(), occupied_.end(), 0);
  std::fill(observed_.begin(), observed_.end(), 0);
  changed_.clear();
  if (tree.getRoot() == nullptr || kz_max_ < kz_min_) return;
  if (std::abs(tree.getResolution() - res_) > 1e-12) {
    throw Error("height slice: the tree's resolution differs from the slice's voxel resolution");
  }
  for_each_leaf_column(tree, grid_, res_, kz_min_, kz_max_,
                       [&](std::size_t i, int z_from, int z_to, bool occ) {
                         const int layers = z_to - z_from + 1;
                         observed_[i] += layers;
                         if (occ) occupied_[i] += layers;
                       });
}

void HeightSlice::set_grid(const geometry::Grid2& grid, const octomap::OcTree& tree) {
  grid_ = grid;
  occupied_.assign(grid_.size(), 0);
  observed_.assign(grid_.size(), 0);
  touched_.assign(grid_.size(), 0);
  recompute(tree);
}

std::vector<std::uint8_t> HeightSlice::occupied_mask() const {
  std::vector<std::uint8_t> mask(grid_.size(), 0);
  for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = occupied_[i] > 0 ? 1 : 0;
  return mask;
}

}  // namespace coseek::mapping
