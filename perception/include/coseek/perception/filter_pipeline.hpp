#pragma once
// The point-cloud filter pipeline used by `coseek map` and by the simulated robot alike:
// non-finite removal (counted), a range pass-through along the optical axis, a voxel-grid
// downsample (default leaf 0.025 m), optional statistical outlier removal, and the transform to
// the world frame. PCL does the work inside the .cpp; the interface is the plain perception::Cloud.

#include <cstddef>
#include <string>

#include <Eigen/Geometry>

#include "coseek/perception/depth_to_cloud.hpp"

namespace coseek::perception {

struct FilterOptions {
  double min_range_m = 0.5;  // pass-through on z in the sensor frame (along the optical axis)
  double max_range_m = 3.5;
  double voxel_leaf_m = 0.025;   // 0 disables the voxel grid
  bool outlier_removal = false;  // PCL StatisticalOutlierRemoval
  int outlier_mean_k = 20;
  double outlier_stddev_mul = 2.0;
};

struct FilterStats {
  std::size_t points_in = 0;
  std::size_t dropped_nonfinite = 0;  // NaN or infinite coordinates
  std::size_t dropped_range = 0;      // outside [min_range_m, max_range_m]
  std::size_t merged_voxel = 0;       // removed by the voxel grid (merged into voxel centroids)
  std::size_t dropped_outliers = 0;
  std::size_t points_out = 0;
};

// Filters a cloud given in the sensor (optical) frame and returns it in the world frame.
[[nodiscard]] Cloud filter_cloud(const Cloud& sensor_cloud, const Eigen::Isometry3d& world_T_sensor,
                                 const FilterOptions& options = {}, FilterStats* stats = nullptr);

// Reads options from a YAML file with keys min_range_m, max_range_m, voxel_leaf_m,
// outlier_removal, outlier_mean_k, outlier_stddev_mul (all optional). Throws coseek::Error
// "FILE:LINE:COLUMN: problem" on an unknown key, a wrong type or an invalid value.
[[nodiscard]] FilterOptions load_filter_options(const std::string& path);
[[nodiscard]] FilterOptions parse_filter_options(const std::string& yaml_text,
                                                 const std::string& name_for_errors);
// Throws coseek::Error when options are inconsistent (negative leaf, min > max, ...).
void validate(const FilterOptions& options);

}  // namespace coseek::perception
