#include "coseek/mapping/height_slice.hpp"

#include <algorithm>
#include <cmath>

#include "coseek/geometry/error.hpp"

namespace coseek::mapping {

namespace {
constexpr int kKeyOffset = 32768;  // OcTree key of the voxel whose lower corner is at 0 (depth 16)
constexpr int kTreeDepth = 16;
}  // namespace

HeightSlice::HeightSlice(const geometry::Grid2& grid, double voxel_resolution_m,
                         const HeightSliceOptions& options)
    : grid_(grid), res_(voxel_resolution_m), options_(options) {
  if (!(res_ > 0.0)) throw Error("height slice: voxel resolution must be positive");
  if (!(options.max_z_m >= options.min_z_m)) {
    throw Error("height slice: max_z_m must not be below min_z_m");
  }
  // Voxel centre height (k - offset + 0.5) * res within [min_z, max_z].
  kz_min_ = static_cast<int>(std::ceil(options.min_z_m / res_ - 0.5 - 1e-9)) + kKeyOffset;
  kz_max_ = static_cast<int>(std::floor(options.max_z_m / res_ - 0.5 + 1e-9)) + kKeyOffset;
  occupied_.assign(grid_.size(), 0);
  observed_.assign(grid_.size(), 0);
  touched_.assign(grid_.size(), 0);
}

bool HeightSlice::cell_of_column(int kx, int ky, std::size_t& index) const {
  const Eigen::Vector2d centre((kx - kKeyOffset + 0.5) * res_, (ky - kKeyOffset + 0.5) * res_);
  const geometry::Cell c = grid_.cell_of(centre);
  if (!grid_.contains(c)) return false;
  index = grid_.index(c);
  return true;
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
  const Eigen::Vector2d lo = grid_.min_corner();
  const Eigen::Vector2d hi = grid_.max_corner();
  const octomap::point3d bbx_min(static_cast<float>(lo.x()), static_cast<float>(lo.y()),
                                 static_cast<float>((kz_min_ - kKeyOffset + 0.5) * res_));
  const octomap::point3d bbx_max(static_cast<float>(hi.x()), static_cast<float>(hi.y()),
                                 static_cast<float>((kz_max_ - kKeyOffset + 0.5) * res_));
  const int kx_lo = tree.coordToKey(lo.x()) - 1, kx_hi = tree.coordToKey(hi.x()) + 1;
  const int ky_lo = tree.coordToKey(lo.y()) - 1, ky_hi = tree.coordToKey(hi.y()) + 1;
  for (auto it = tree.begin_leafs_bbx(bbx_min, bbx_max), end = tree.end_leafs_bbx(); it != end;
       ++it) {
    // The leaf covers 2^(16 - depth) keys per axis starting at its lowest key.
    const int span = 1 << (kTreeDepth - static_cast<int>(it.getDepth()));
    const double half = 0.5 * it.getSize();
    const int kx0 = tree.coordToKey(it.getX() - half + 0.5 * res_);
    const int ky0 = tree.coordToKey(it.getY() - half + 0.5 * res_);
    const int kz0 = tree.coordToKey(it.getZ() - half + 0.5 * res_);
    const int z_from = std::max(kz0, kz_min_);
    const int z_to = std::min(kz0 + span - 1, kz_max_);
    if (z_from > z_to) continue;
    const int layers = z_to - z_from + 1;
    const bool occ = tree.isNodeOccupied(*it);
    // Columns beyond the grid (with one key of margin) cannot map into it.
    const int kx_to = std::min(kx0 + span - 1, kx_hi);
    const int ky_to = std::min(ky0 + span - 1, ky_hi);
    for (int kx = std::max(kx0, kx_lo); kx <= kx_to; ++kx) {
      for (int ky = std::max(ky0, ky_lo); ky <= ky_to; ++ky) {
        std::size_t i = 0;
        if (!cell_of_column(kx, ky, i)) continue;
        observed_[i] += layers;
        if (occ) occupied_[i] += layers;
      }
    }
  }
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
