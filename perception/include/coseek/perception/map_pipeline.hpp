#pragma once
// The frame-to-map pipeline (thesis 3.1) of `coseek map` and of the robot: RGB-D frames through
// depth to cloud, the PCL filter pipeline, the VoxelMap, the height slice at desk height; laser
// scans into the 2D occupancy grid; incremental frontiers and the LabelMap. Frames and scans are
// processed in the order they are given: the result is the same for the same inputs and options.
// Recorded sequences are fed to it by datasets::map_sequence (coseek/datasets/map_sequence.hpp).
// docs/map_command.md.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coseek/mapping/frontiers.hpp"
#include "coseek/mapping/height_slice.hpp"
#include "coseek/mapping/label_map.hpp"
#include "coseek/mapping/occupancy_grid.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/perception/depth_to_cloud.hpp"
#include "coseek/perception/filter_pipeline.hpp"

namespace coseek::perception {

// Where the 2D occupancy grid comes from.
enum class OccupancySource {
  kLaserScans,      // scans.txt through OccupancyGrid::integrate (thesis 3.1.1)
  kProjectedVoxels  // no scans: voxel columns projected over a low height band (octomap_server's
                    // projected map)
};

// How a frame's points are thinned before they reach the voxel map.
enum class FramePrefilter : std::uint8_t {
  // The PCL filter pipeline of MapPipelineOptions::filter (range pass, voxel grid, optional
  // outlier removal), as `coseek map` configures it.
  kFilterPipeline,
  // Only the filter's range pass, in one pass over the stride pixels and straight into the world
  // frame. The voxel map keeps one endpoint (and one ray) per distinct voxel anyway, so the
  // occupied set is the voxel grid's; free space differs by sub-voxel ray offsets only. Falls back
  // to kFilterPipeline when outlier removal is on.
  kVoxelKey,
};

struct MapPipelineOptions {
  double voxel_resolution_m = 0.05;
  double grid_resolution_m = 0.05;
  double max_range_m = 3.5;  // depth readings beyond it are dropped; the VoxelMap's ray range
  int depth_stride = 1;      // use every n-th depth pixel in u and v
  mapping::HeightSliceOptions slice;  // desk-height band, 0.55-0.90 m
  FilterOptions filter;
  double frontier_min_length_m = 0.3;
  bool use_scans = true;  // false: ignore scans.txt and project the voxel map instead
  // Band of the projected map used without scans (m above the floor): a column is occupied when a
  // voxel whose centre lies in the band is occupied, free when the band is observed without one.
  double projected_min_z_m = 0.1;
  double projected_max_z_m = 0.5;
  std::size_t frame_stride = 1;  // use every k-th frame (and all scans up to the last one used)
  std::size_t max_frames = 0;    // frames to use after striding; 0 = all
  // Grid bounds (datasets::map_sequence): the desks and obstacles of scene_truth.json plus this
  // margin when the file is present; the grid grows on demand beyond them (and from nothing
  // without the file).
  bool bounds_from_truth = true;
  double bounds_margin_m = 1.0;
  double grow_margin_m = 2.0;
};

struct MapPipelineStats {
  std::size_t frames = 0;  // RGB-D frames integrated
  std::size_t frames_in_sequence = 0;
  std::size_t scans = 0;                 // laser scans integrated
  std::size_t points_in = 0;             // depth pixels looked at
  std::size_t dropped_invalid = 0;       // no reading (0), NaN, inf or negative depth
  std::size_t dropped_out_of_range = 0;  // depth outside the camera's / max range
  std::size_t dropped_filter = 0;        // removed by the filter's non-finite and range passes
  std::size_t merged_voxel = 0;          // merged by the filter's voxel grid
  std::size_t dropped_outliers = 0;
  std::size_t points_filtered = 0;  // points integrated into the voxel map
  std::size_t occupied_voxels = 0;  // at the finest resolution
  std::size_t free_voxels = 0;
  std::size_t slice_cells = 0;  // desk-height slice cells occupied
  std::size_t frontiers = 0;
  std::size_t grid_growths = 0;
  OccupancySource occupancy_source = OccupancySource::kLaserScans;
  bool bounds_from_truth = false;
  double wall_s = 0.0;
};

// (done, total) in frames; may throw to abort.
using MapProgress = std::function<void(std::size_t, std::size_t)>;
// Called after each frame is integrated (the map, slice and frontiers include it).
using MapFrameHook = std::function<void(const RgbdFrame&)>;

class MapPipeline {
 public:
  explicit MapPipeline(const MapPipelineOptions& options = {});
  ~MapPipeline();
  MapPipeline(const MapPipeline&) = delete;
  MapPipeline& operator=(const MapPipeline&) = delete;

  // The steps of a map, for callers feeding their own data (datasets::map_sequence reads a
  // recorded sequence through them).
  void integrate_frame(const RgbdFrame& frame);
  // The same with a choice of prefilter (integrate_frame(frame) uses kFilterPipeline).
  void integrate_frame(const RgbdFrame& frame, FramePrefilter prefilter);
  void integrate_scan(const mapping::LaserScan& scan);
  // Sets the grid bounds (before the first frame or scan).
  void set_bounds(const Eigen::Vector2d& min_world, const Eigen::Vector2d& max_world);
  // The occupancy grid from the voxel map's projected band instead of laser scans (before the
  // first frame; a sequence without scans).
  void use_projected_occupancy();
  // Builds the LabelMap and finishes the statistics.
  void finish();

  [[nodiscard]] const MapPipelineOptions& options() const { return options_; }
  [[nodiscard]] const MapPipelineStats& stats() const { return stats_; }
  // For a sequence reader's own figures (frames in the sequence, bounds source, wall time).
  [[nodiscard]] MapPipelineStats& stats() { return stats_; }
  [[nodiscard]] const mapping::VoxelMap& voxel_map() const { return voxels_; }
  [[nodiscard]] const mapping::OccupancyGrid& occupancy() const { return grid_; }
  // The desk-height slice; nullptr before the grid has bounds.
  [[nodiscard]] const mapping::HeightSlice* slice() const { return slice_.get(); }
  [[nodiscard]] const mapping::FrontierMap& frontiers() const { return frontiers_; }
  // Occupancy states, desk-height cells (occupied, flagged kSeenByRobot) and the robot path;
  // valid after finish().
  [[nodiscard]] const mapping::LabelMap& label_map() const { return labels_; }
  [[nodiscard]] mapping::LabelMap& label_map() { return labels_; }
  // Robot path in the plane (laser poses, or camera positions without scans).
  [[nodiscard]] const std::vector<Eigen::Vector2d>& path() const { return path_; }

 private:
  // Grows the grid (and the slices with it) to cover [min, max]; true when it grew.
  bool cover(const Eigen::Vector2d& min_world, const Eigen::Vector2d& max_world);
  void ensure_slices();
  void follow_grid();
  void update_projected();
  // The world points of `frame` by the range pass alone (FramePrefilter::kVoxelKey).
  void range_pass_points(const RgbdFrame& frame);
  // The world points of `frame` through depth to cloud and the PCL filter pipeline.
  void filtered_points(const RgbdFrame& frame);

  MapPipelineOptions options_;
  MapPipelineStats stats_;
  mapping::VoxelMap voxels_;
  mapping::OccupancyGrid grid_;
  std::unique_ptr<mapping::HeightSlice> slice_;
  std::unique_ptr<mapping::HeightSlice> projected_;  // without scans
  mapping::FrontierMap frontiers_;
  mapping::LabelMap labels_;
  std::vector<Eigen::Vector2d> path_;
  std::vector<Eigen::Vector3f> world_points_;  // the frame's points, kept to reuse the memory
  bool projected_mode_ = false;
};

// Counts the occupied and free voxels of a tree at its finest resolution (a pruned leaf counts
// for every voxel it covers).
void count_voxels(const octomap::OcTree& tree, std::size_t& occupied, std::size_t& free);

// The projected band as HeightSlice options.
[[nodiscard]] inline mapping::HeightSliceOptions projected_band(const MapPipelineOptions& o) {
  return {o.projected_min_z_m, o.projected_max_z_m};
}

}  // namespace coseek::perception
