#pragma once
// The 3D voxel map of record: an octomap::OcTree (thesis 3.1.2, "Octomap [9]") filled from depth
// clouds in the world frame. Integration computes the same per-frame update sets as
// OcTree::insertPointCloud (each observed voxel gets one hit or one miss per frame, occupied wins)
// and applies them to the OcTree in one sorted pass, which is an order of magnitude faster than
// per-key updateNode() calls. Every query answers from the OcTree itself. docs/mapping_voxel.md.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include <octomap/OcTree.h>
#include <Eigen/Core>

namespace coseek::mapping {

enum class VoxelState : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

// How free space is carved for a frame.
enum class RayCasting : std::uint8_t {
  // One ray per distinct endpoint voxel, to the first point that fell into it (default; the
  // free set differs from per-point casting only by sub-voxel ray offsets).
  kPerEndpointVoxel,
  // One ray per point: exactly the update sets of OcTree::insertPointCloud (slower).
  kPerPoint,
};

struct VoxelMapOptions {
  double resolution_m = 0.05;
  // Points farther than this from the sensor origin only carve free space up to this range, as
  // in insertPointCloud; negative = unlimited.
  double max_range_m = 3.5;
  // OctoMap's sensor model defaults.
  double prob_hit = 0.7;
  double prob_miss = 0.4;
  double clamping_min = 0.1192;
  double clamping_max = 0.971;
  double occupancy_threshold = 0.5;
  RayCasting ray_casting = RayCasting::kPerEndpointVoxel;
};

// A voxel whose state (unknown / free / occupied) changed in the last integration.
struct VoxelChange {
  octomap::OcTreeKey key;
  VoxelState before = VoxelState::kUnknown;
  VoxelState after = VoxelState::kUnknown;
};

struct IntegrationStats {
  std::size_t points_in = 0;
  std::size_t dropped_nonfinite = 0;    // NaN or infinite coordinates
  std::size_t dropped_outside_map = 0;  // outside the OcTree's key range
  std::size_t beyond_max_range = 0;     // carved free space only, up to max_range_m
  std::size_t rays_cast = 0;
  std::size_t free_updates = 0;
  std::size_t occupied_updates = 0;
  std::size_t state_changes = 0;
};

class VoxelMap {
 public:
  explicit VoxelMap(const VoxelMapOptions& options = {});
  ~VoxelMap();
  VoxelMap(VoxelMap&&) noexcept;
  VoxelMap& operator=(VoxelMap&&) noexcept;
  VoxelMap(const VoxelMap&) = delete;
  VoxelMap& operator=(const VoxelMap&) = delete;

  // Integrates one cloud of world points seen from `sensor_origin_world`. NaN/inf points are
  // dropped and counted. Afterwards last_changes() lists the voxels whose state changed.
  IntegrationStats integrate(const std::vector<Eigen::Vector3f>& points_world,
                             const Eigen::Vector3d& sensor_origin_world);

  // Empties the map (keeps the options and the per-frame working memory).
  void clear();

  // Writes `.bt` (binary occupancy, as octovis opens) or `.ot` (full log-odds) by the extension,
  // atomically. Throws coseek::Error for another extension or an unwritable path.
  void save(const std::filesystem::path& path) const;
  // Reads a `.bt` or `.ot` file (resolution from the file, sensor model from `options`). Throws
  // coseek::Error naming the file when it is missing, truncated or not an OcTree.
  [[nodiscard]] static VoxelMap load(const std::filesystem::path& path,
                                     const VoxelMapOptions& options = {});

  [[nodiscard]] const octomap::OcTree& tree() const { return *tree_; }
  [[nodiscard]] const VoxelMapOptions& options() const { return options_; }
  [[nodiscard]] double resolution_m() const { return tree_->getResolution(); }

  [[nodiscard]] VoxelState state(const octomap::OcTreeKey& key) const;
  // State of the voxel containing a world point (kUnknown outside the map).
  [[nodiscard]] VoxelState state_at(const Eigen::Vector3d& point_world) const;
  [[nodiscard]] const std::vector<VoxelChange>& last_changes() const { return changes_; }

 private:
  explicit VoxelMap(std::unique_ptr<octomap::OcTree> tree, const VoxelMapOptions& options);
  void apply_sensor_model();

  VoxelMapOptions options_;
  std::unique_ptr<octomap::OcTree> tree_;
  std::vector<VoxelChange> changes_;
  struct Scratch;
  std::unique_ptr<Scratch> scratch_;  // per-frame working sets, kept to reuse their memory
};

// How far two trees agree, voxel by voxel at full depth (pruned leaves count for every voxel
// they cover): Jaccard indices |A n B| / |A u B| of the occupied sets and of the free sets (1 when
// both sets are empty).
struct VoxelAgreement {
  double occupied_jaccard = 1.0;
  double free_jaccard = 1.0;
  std::size_t occupied_a = 0, occupied_b = 0, occupied_both = 0;
  std::size_t free_a = 0, free_b = 0, free_both = 0;
};
[[nodiscard]] VoxelAgreement compare_voxels(const octomap::OcTree& a, const octomap::OcTree& b);

// The state of a node value under the tree's threshold.
[[nodiscard]] inline VoxelState classify(const octomap::OcTree& tree,
                                         const octomap::OcTreeNode* node) {
  if (node == nullptr) return VoxelState::kUnknown;
  return tree.isNodeOccupied(node) ? VoxelState::kOccupied : VoxelState::kFree;
}

}  // namespace coseek::mapping
