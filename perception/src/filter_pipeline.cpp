#include "coseek/perception/filter_pipeline.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <pcl/common/transforms.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <yaml-cpp/yaml.h>

#include "coseek/core/error.hpp"

namespace coseek::perception {

namespace {

using PclCloud = pcl::PointCloud<pcl::PointXYZRGB>;

Error yaml_error(const std::string& file, const YAML::Mark& mark, const std::string& message) {
  return Error::at(file, mark.line + 1, mark.column + 1, message);
}

}  // namespace

void validate(const FilterOptions& o) {
  if (!(o.min_range_m >= 0.0)) throw Error("filter: min_range_m must be >= 0");
  if (!(o.max_range_m > o.min_range_m)) throw Error("filter: max_range_m must exceed min_range_m");
  if (!(o.voxel_leaf_m >= 0.0)) throw Error("filter: voxel_leaf_m must be >= 0 (0 disables it)");
  if (o.outlier_mean_k < 1) throw Error("filter: outlier_mean_k must be >= 1");
  if (!(o.outlier_stddev_mul > 0.0)) throw Error("filter: outlier_stddev_mul must be > 0");
}

Cloud filter_cloud(const Cloud& sensor_cloud, const Eigen::Isometry3d& world_T_sensor,
                   const FilterOptions& options, FilterStats* stats) {
  validate(options);
  FilterStats s;
  s.points_in = sensor_cloud.size();
  const bool colored = sensor_cloud.has_colors();

  // Non-finite removal and the range pass-through in one pass (z along the optical axis).
  auto cloud = std::make_shared<PclCloud>();
  cloud->reserve(sensor_cloud.size());
  for (std::size_t i = 0; i < sensor_cloud.size(); ++i) {
    const Eigen::Vector3f& p = sensor_cloud.points[i];
    if (!p.allFinite()) {
      ++s.dropped_nonfinite;
      continue;
    }
    if (p.z() < options.min_range_m || p.z() > options.max_range_m) {
      ++s.dropped_range;
      continue;
    }
    pcl::PointXYZRGB q;
    q.x = p.x();
    q.y = p.y();
    q.z = p.z();
    if (colored) {
      q.r = sensor_cloud.colors[i][0];
      q.g = sensor_cloud.colors[i][1];
      q.b = sensor_cloud.colors[i][2];
    }
    cloud->push_back(q);
  }
  cloud->is_dense = true;

  if (options.voxel_leaf_m > 0.0 && !cloud->empty()) {
    auto down = std::make_shared<PclCloud>();
    pcl::VoxelGrid<pcl::PointXYZRGB> grid;
    grid.setInputCloud(cloud);
    const float leaf = static_cast<float>(options.voxel_leaf_m);
    grid.setLeafSize(leaf, leaf, leaf);
    grid.filter(*down);
    s.merged_voxel = cloud->size() - down->size();
    cloud = down;
  }
  if (options.outlier_removal && cloud->size() > static_cast<std::size_t>(options.outlier_mean_k)) {
    auto kept = std::make_shared<PclCloud>();
    pcl::StatisticalOutlierRemoval<pcl::PointXYZRGB> sor;
    sor.setInputCloud(cloud);
    sor.setMeanK(options.outlier_mean_k);
    sor.setStddevMulThresh(options.outlier_stddev_mul);
    sor.filter(*kept);
    s.dropped_outliers = cloud->size() - kept->size();
    cloud = kept;
  }
  PclCloud world;
  // An empty cloud would make PCL warn about a zero width; there is nothing to transform.
  if (!cloud->empty()) {
    pcl::transformPointCloud(*cloud, world, world_T_sensor.matrix().cast<float>());
  }

  Cloud out;
  out.points.reserve(world.size());
  if (colored) out.colors.reserve(world.size());
  for (const auto& q : world.points) {
    out.points.emplace_back(q.x, q.y, q.z);
    if (colored) out.colors.push_back({q.r, q.g, q.b});
  }
  s.points_out = out.size();
  if (stats != nullptr) *stats = s;
  return out;
}

FilterOptions parse_filter_options(const std::string& yaml_text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw yaml_error(file, e.mark, e.msg);
  }
  FilterOptions o;
  if (!root || root.IsNull()) return o;
  if (!root.IsMap()) throw yaml_error(file, root.Mark(), "expected a mapping of filter options");
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    auto number = [&]() {
      try {
        return v.as<double>();
      } catch (const YAML::Exception&) {
        throw yaml_error(file, v.Mark(), "'" + key + "' must be a number");
      }
    };
    if (key == "min_range_m") {
      o.min_range_m = number();
    } else if (key == "max_range_m") {
      o.max_range_m = number();
    } else if (key == "voxel_leaf_m") {
      o.voxel_leaf_m = number();
    } else if (key == "outlier_stddev_mul") {
      o.outlier_stddev_mul = number();
    } else if (key == "outlier_mean_k") {
      try {
        o.outlier_mean_k = v.as<int>();
      } catch (const YAML::Exception&) {
        throw yaml_error(file, v.Mark(), "'outlier_mean_k' must be an integer");
      }
    } else if (key == "outlier_removal") {
      try {
        o.outlier_removal = v.as<bool>();
      } catch (const YAML::Exception&) {
        throw yaml_error(file, v.Mark(), "'outlier_removal' must be true or false");
      }
    } else {
      throw yaml_error(file, kv.first.Mark(),
                       "unknown key '" + key +
                           "' (known: min_range_m, max_range_m, voxel_leaf_m, outlier_removal, "
                           "outlier_mean_k, outlier_stddev_mul)");
    }
  }
  try {
    validate(o);
  } catch (const Error& e) {
    throw Error::in_file(file, e.what());
  }
  return o;
}

FilterOptions load_filter_options(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error::in_file(path, "cannot open filter options");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_filter_options(ss.str(), path);
}

}  // namespace coseek::perception
