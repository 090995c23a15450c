#pragma once
// Voxel maps built from voxel-aligned boxes, for the planner's voxel tests (occlusion, the body).

#include <octomap/OcTree.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coseek/mapping/voxel_map.hpp"

namespace coseek::reasoning::testing {

constexpr double kVoxel = 0.05;
constexpr int kKeyOffset = 32768;  // OcTree key of index 0 (16-level tree)

// Voxel-aligned box: index ranges [lo, hi) at kVoxel.
struct VoxelBox {
  Eigen::Vector3i lo, hi;
  [[nodiscard]] Eigen::Vector3d min_m() const { return lo.cast<double>() * kVoxel; }
  [[nodiscard]] Eigen::Vector3d max_m() const { return hi.cast<double>() * kVoxel; }
};

inline VoxelBox box_m(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  return {(lo / kVoxel).array().round().cast<int>(), (hi / kVoxel).array().round().cast<int>()};
}

// A voxel map with the given boxes occupied and the given boxes free (written as .bt under
// $COSEEK_TEST_TMP/`folder`, read back by the map's own loader).
inline mapping::VoxelMap voxel_map(const std::string& folder, const std::vector<VoxelBox>& occupied,
                                   const std::vector<VoxelBox>& free = {}) {
  octomap::OcTree tree(kVoxel);
  auto fill = [&](const VoxelBox& b, bool occ) {
    for (int k = b.lo.z(); k < b.hi.z(); ++k)
      for (int j = b.lo.y(); j < b.hi.y(); ++j)
        for (int i = b.lo.x(); i < b.hi.x(); ++i)
          tree.updateNode(octomap::OcTreeKey(i + kKeyOffset, j + kKeyOffset, k + kKeyOffset), occ);
  };
  for (const auto& b : free) fill(b, false);
  for (const auto& b : occupied) fill(b, true);
  const char* root = std::getenv("COSEEK_TEST_TMP");
  const std::filesystem::path dir = std::filesystem::path(root ? root : "/tmp") / folder;
  std::filesystem::create_directories(dir);
  static int n = 0;
  const std::filesystem::path path = dir / ("map" + std::to_string(n++) + ".bt");
  tree.writeBinary(path.string());
  return mapping::VoxelMap::load(path);
}

}  // namespace coseek::reasoning::testing
