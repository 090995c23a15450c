#include <cstdint>

#include "coseek/mapping/voxel_map.hpp"
#include "voxel_map_keys.hpp"

namespace coseek::mapping {

namespace {

// Calls f(packed key, occupied) for every full-depth voxel under the tree's leaves.
template <class F>
void for_each_voxel(const octomap::OcTree& tree, F&& f) {
  const double res = tree.getResolution();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const int span = 1 << (16 - static_cast<int>(it.getDepth()));
    const double half = 0.5 * it.getSize();
    const int k0 = tree.coordToKey(it.getX() - half + 0.5 * res);
    const int k1 = tree.coordToKey(it.getY() - half + 0.5 * res);
    const int k2 = tree.coordToKey(it.getZ() - half + 0.5 * res);
    const bool occupied = tree.isNodeOccupied(*it);
    for (int a = 0; a < span; ++a) {
      for (int b = 0; b < span; ++b) {
        for (int c = 0; c < span; ++c) {
          f(detail::pack(octomap::OcTreeKey(static_cast<octomap::key_type>(k0 + a),
                                            static_cast<octomap::key_type>(k1 + b),
                                            static_cast<octomap::key_type>(k2 + c))),
            occupied);
        }
      }
    }
  }
}

double jaccard(std::size_t a, std::size_t b, std::size_t both) {
  const std::size_t either = a + b - both;
  return either == 0 ? 1.0 : static_cast<double>(both) / static_cast<double>(either);
}

}  // namespace

VoxelAgreement compare_voxels(const octomap::OcTree& a, const octomap::OcTree& b) {
  VoxelAgreement r;
  detail::FlatKeySet occupied_a, free_a;
  for_each_voxel(a, [&](std::uint64_t k, bool occ) { (occ ? occupied_a : free_a).insert(k); });
  r.occupied_a = occupied_a.size();
  r.free_a = free_a.size();
  for_each_voxel(b, [&](std::uint64_t k, bool occ) {
    if (occ) {
      ++r.occupied_b;
      r.occupied_both += occupied_a.contains(k);
    } else {
      ++r.free_b;
      r.free_both += free_a.contains(k);
    }
  });
  r.occupied_jaccard = jaccard(r.occupied_a, r.occupied_b, r.occupied_both);
  r.free_jaccard = jaccard(r.free_a, r.free_b, r.free_both);
  return r;
}

}  // namespace coseek::mapping
