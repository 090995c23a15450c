#include "coseek/perception/map_pipeline.hpp"

#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>

#include "coseek/core/error.hpp"

namespace coseek::perception {
namespace {

mapping::VoxelMapOptions voxel_options(const MapPipelineOptions& o) {
  mapping::VoxelMapOptions v;
  v.resolution_m = o.voxel_resolution_m;
  v.max_range_m = o.max_range_m;
  return v;
}

mapping::OccupancyGridOptions grid_options(const MapPipelineOptions& o) {
  mapping::OccupancyGridOptions g;
  g.resolution_m = o.grid_resolution_m;
  g.grow_on_demand = true;
  g.grow_margin_m = o.grow_margin_m;
  return g;
}

mapping::FrontierOptions frontier_options(const MapPipelineOptions& o) {
  mapping::FrontierOptions f;
  f.min_length_m = o.frontier_min_length_m;
  return f;
}

void validate(const MapPipelineOptions& o) {
  if (!(o.voxel_resolution_m > 0.0) || !(o.grid_resolution_m > 0.0))
    throw Error("map: resolutions must be positive");
  if (!(o.max_range_m > 0.0)) throw Error("map: max range must be positive");
  if (o.depth_stride < 1) throw Error("map: depth stride must be at least 1");
  if (o.frame_stride < 1) throw Error("map: frame stride must be at least 1");
  if (!(o.slice.min_z_m <= o.slice.max_z_m)) throw Error("map: slice band min above max");
  if (!(o.projected_min_z_m <= o.projected_max_z_m))
    throw Error("map: projected band min above max");
  perception::validate(o.filter);
}

// CellState of a projected column.
mapping::CellState projected_state(mapping::VoxelState s) {
  switch (s) {
    case mapping::VoxelState::kOccupied:
      return mapping::CellState::kOccupied;
    case mapping::VoxelState::kFree:
      return mapping::CellState::kFree;
    default:
      return mapping::CellState::kUnknown;
  }
}

}  // namespace

void count_voxels(const octomap::OcTree& tree, std::size_t& occupied, std::size_t& free) {
  occupied = 0;
  free = 0;
  const unsigned max_depth = tree.getTreeDepth();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const unsigned levels = max_depth - it.getDepth();
    const std::size_t n = std::size_t{1} << (3 * levels);
    if (tree.isNodeOccupied(*it))
      occupied += n;
    else
      free += n;
  }
}

MapPipeline::MapPipeline(const MapPipelineOptions& options)
    : options_(options),
      voxels_((validate(options), voxel_options(options))),
      grid_(grid_options(options)),
      frontiers_(frontier_options(options)) {
  projected_mode_ = !options_.use_scans;
  stats_.occupancy_source =
      projected_mode_ ? OccupancySource::kProjectedVoxels : OccupancySource::kLaserScans;
}

MapPipeline::~MapPipeline() = default;

void MapPipeline::set_bounds(const Eigen::Vector2d& min_world, const Eigen::Vector2d& max_world) {
  if (grid_.grid().size() != 0) throw Error("map: bounds must be set before the first frame");
  // Grid2::covering floors the origin to a multiple of the resolution: cells align with voxels.
  grid_ = mapping::OccupancyGrid(
      geometry::Grid2::covering(min_world, max_world, options_.grid_resolution_m),
      grid_options(options_));
  ensure_slices();
}

void MapPipeline::use_projected_occupancy() {
  projected_mode_ = true;
  stats_.occupancy_source = OccupancySource::kProjectedVoxels;
  if (slice_ && !projected_)
    projected_ = std::make_unique<mapping::HeightSlice>(grid_.grid(), voxels_.resolution_m(),
                                                        projected_band(options_));
}

void MapPipeline::ensure_slices() {
  if (slice_ || grid_.grid().size() == 0) return;
  slice_ =
      std::make_unique<mapping::HeightSlice>(grid_.grid(), voxels_.resolution_m(), options_.slice);
  if (projected_mode_)
    projected_ = std::make_unique<mapping::HeightSlice>(grid_.grid(), voxels_.resolution_m(),
                                                        projected_band(options_));
}

// After the occupancy grid grew: the slices take the new grid and recount from the tree; without
// scans the occupancy states and frontiers are rebuilt from the projected slice.
void MapPipeline::follow_grid() {
  ++stats_.grid_growths;
  if (!slice_) {
    ensure_slices();
    slice_->recompute(voxels_.tree());
    if (projected_) projected_->recompute(voxels_.tree());
  } else {
    slice_->set_grid(grid_.grid(), voxels_.tree());
    if (projected_) projected_->set_grid(grid_.grid(), voxels_.tree());
  }
  if (projected_mode_) {
    const geometry::Grid2& g = grid_.grid();
    for (std::size_t i = 0; i < g.size(); ++i) {
      const geometry::Cell c = g.cell_at(i);
      grid_.set_state(c, projected_state(projected_->state(c)));
    }
    frontiers_.recompute(g, grid_.states());
  }
}

bool MapPipeline::cover(const Eigen::Vector2d& min_world, const Eigen::Vector2d& max_world) {
  const geometry::Grid2& g = grid_.grid();
  if (g.size() != 0) {
    const Eigen::Vector2d lo = g.min_corner(), hi = g.max_corner();
    if (min_world.x() >= lo.x() && min_world.y() >= lo.y() && max_world.x() < hi.x() &&
        max_world.y() < hi.y())
      return false;
  }
  if (!grid_.grow_to_cover(min_world, max_world, options_.grow_margin_m)) return false;
  follow_grid();
  return true;
}

void MapPipeline::integrate_frame(const perception::RgbdFrame& frame) {
  integrate_frame(frame, FramePrefilter::kFilterPipeline);
}

void MapPipeline::range_pass_points(const perception::RgbdFrame& frame) {
  const perception::CameraIntrinsics& k = frame.intrinsics;
  const std::size_t pixels = static_cast<std::size_t>(std::max(k.width, 0)) *
                             static_cast<std::size_t>(std::max(k.height, 0));
  if (k.width <= 0 || k.height <= 0) throw Error("depth to cloud: image size must be positive");
  if (frame.depth_m.size() != pixels) {
    throw Error("depth to cloud: depth image has " + std::to_string(frame.depth_m.size()) +
                " pixels, the intrinsics say " + std::to_string(k.width) + "x" +
                std::to_string(k.height));
  }
  const int stride = options_.depth_stride;
  // The limits of depth_to_camera_cloud, then the filter's pass-through (both on z).
  const double min_z = k.min_depth_m;
  const double max_z = std::min(options_.max_range_m, k.max_depth_m);
  const double filter_min = options_.filter.min_range_m, filter_max = options_.filter.max_range_m;
  const Eigen::Matrix4f m = frame.world_T_camera.matrix().cast<float>();
  const Eigen::Matrix3f rot = m.topLeftCorner<3, 3>();
  const Eigen::Vector3f trans = m.topRightCorner<3, 1>();
  world_points_.clear();
  world_points_.reserve(pixels / (static_cast<std::size_t>(stride) * stride) + 1);
  std::size_t in = 0, invalid = 0, out_of_range = 0, filtered = 0;
  const double inv_fx = 1.0 / k.fx, inv_fy = 1.0 / k.fy;
  for (int v = 0; v < k.height; v += stride) {
    const double ray_y = (v - k.cy) * inv_fy;
    const float* row = frame.depth_m.data() + frame.pixel(0, v);
    for (int u = 0; u < k.width; u += stride) {
      ++in;
      const float z = row[u];
      if (!std::isfinite(z) || z <= 0.0f) {
        ++invalid;
        continue;
      }
      if (z < min_z || z > max_z) {
        ++out_of_range;
        continue;
      }
      if (z < filter_min || z > filter_max) {
        ++filtered;
        continue;
      }
      const Eigen::Vector3f p(static_cast<float>((u - k.cx) * inv_fx * z),
                              static_cast<float>(ray_y * z), z);
      world_points_.push_back(rot * p + trans);
    }
  }
  stats_.points_in += in;
  stats_.dropped_invalid += invalid;
  stats_.dropped_out_of_range += out_of_range;
  stats_.dropped_filter += filtered;
}

void MapPipeline::integrate_frame(const perception::RgbdFrame& frame, FramePrefilter prefilter) {
  if (prefilter == FramePrefilter::kVoxelKey && !options_.filter.outlier_removal) {
    range_pass_points(frame);
  } else {
    filtered_points(frame);
  }
  stats_.points_filtered += world_points_.size();
  const std::vector<Eigen::Vector3f>& points = world_points_;
  const Eigen::Vector3d origin = frame.world_T_camera.translation();
  // The columns this frame can change: its points and the rays to them from the origin.
  Eigen::Vector2d lo = origin.head<2>(), hi = origin.head<2>();
  for (const Eigen::Vector3f& p : points) {
    lo = lo.cwiseMin(p.head<2>().cast<double>());
    hi = hi.cwiseMax(p.head<2>().cast<double>());
  }
  cover(lo, hi);
  ensure_slices();

  voxels_.integrate(points, origin);
  slice_->update(voxels_.last_changes());
  if (projected_mode_) {
    path_.push_back(origin.head<2>());
    projected_->update(voxels_.last_changes());
    update_projected();
  }
  ++stats_.frames;
}

void MapPipeline::filtered_points(const perception::RgbdFrame& frame) {
  perception::DepthToCloudOptions depth;
  depth.max_depth_m = std::min(options_.max_range_m, frame.intrinsics.max_depth_m);
  depth.stride = options_.depth_stride;
  perception::CloudStats cs;
  const perception::Cloud camera_cloud = perception::depth_to_camera_cloud(frame, depth, &cs);
  stats_.points_in += cs.points_in;
  stats_.dropped_invalid += cs.dropped_invalid;
  stats_.dropped_out_of_range += cs.dropped_out_of_range;

  perception::FilterStats fs;
  perception::Cloud world =
      perception::filter_cloud(camera_cloud, frame.world_T_camera, options_.filter, &fs);
  stats_.dropped_filter += fs.dropped_nonfinite + fs.dropped_range;
  stats_.merged_voxel += fs.merged_voxel;
  stats_.dropped_outliers += fs.dropped_outliers;
  world_points_ = std::move(world.points);
}

void MapPipeline::update_projected() {
  const geometry::Grid2& g = grid_.grid();
  std::vector<std::uint32_t> changed;
  changed.reserve(projected_->last_changed_cells().size());
  for (const geometry::Cell& c : projected_->last_changed_cells()) {
    grid_.set_state(c, projected_state(projected_->state(c)));
    changed.push_back(static_cast<std::uint32_t>(g.index(c)));
  }
  std::sort(changed.begin(), changed.end());
  frontiers_.update(g, grid_.states(), changed);
}

void MapPipeline::integrate_scan(const mapping::LaserScan& scan) {
  if (projected_mode_) return;
  const mapping::ScanUpdate u = grid_.integrate(scan);
  if (u.grew) follow_grid();
  ensure_slices();
  frontiers_.update(grid_);
  path_.push_back(scan.world_T_laser.position());
  ++stats_.scans;
}

void MapPipeline::finish() {
  count_voxels(voxels_.tree(), stats_.occupied_voxels, stats_.free_voxels);
  stats_.frontiers = frontiers_.frontiers().size();
  labels_ = mapping::LabelMap(grid_.grid());
  if (grid_.grid().size() == 0) return;
  labels_.update_occupancy(grid_);
  labels_.set_frontiers(frontiers_.frontiers());
  stats_.slice_cells = 0;
  if (slice_) {
    const geometry::Grid2& g = grid_.grid();
    for (std::size_t i = 0; i < g.size(); ++i) {
      const geometry::Cell c = g.cell_at(i);
      if (slice_->occupied(c)) {
        labels_.add_coverage(c, mapping::kSeenByRobot);
        ++stats_.slice_cells;
      }
    }
  }
  labels_.mark_path(path_, mapping::kRobotPath);
}

}  // namespace coseek::perception
