#include "coseek/perception/depth_to_cloud.hpp"

#include <cmath>
#include <string>

#include "coseek/core/error.hpp"
#include "depth_to_cloud_pcl.hpp"

namespace coseek::perception {

namespace {

Cloud back_project(const RgbdFrame& frame, const DepthToCloudOptions& options,
                   const Eigen::Isometry3d* world_T_camera, CloudStats* stats_out) {
  const CameraIntrinsics& k = frame.intrinsics;
  const std::size_t pixels = static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height);
  if (k.width <= 0 || k.height <= 0) throw Error("depth to cloud: image size must be positive");
  if (frame.depth_m.size() != pixels) {
    throw Error("depth to cloud: depth image has " + std::to_string(frame.depth_m.size()) +
                " pixels, the intrinsics say " + std::to_string(k.width) + "x" +
                std::to_string(k.height));
  }
  if (options.stride < 1) throw Error("depth to cloud: stride must be at least 1");
  const bool color = frame.rgb.size() == 3 * pixels;
  const double min_z = options.min_depth_m.value_or(k.min_depth_m);
  const double max_z = options.max_depth_m.value_or(k.max_depth_m);
  const Eigen::Matrix3f rot = world_T_camera != nullptr
                                  ? world_T_camera->linear().cast<float>().eval()
                                  : Eigen::Matrix3f::Identity().eval();
  const Eigen::Vector3f trans = world_T_camera != nullptr
                                    ? world_T_camera->translation().cast<float>().eval()
                                    : Eigen::Vector3f::Zero().eval();

  Cloud cloud;
  CloudStats stats;
  cloud.points.reserve(pixels / (static_cast<std::size_t>(options.stride) * options.stride));
  const double inv_fx = 1.0 / k.fx, inv_fy = 1.0 / k.fy;
  for (int v = 0; v < k.height; v += options.stride) {
    const double ray_y = (v - k.cy) * inv_fy;
    for (int u = 0; u < k.width; u += options.stride) {
      ++stats.points_in;
      const std::size_t i = frame.pixel(u, v);
      const float z = frame.depth_m[i];
      if (!std::isfinite(z) || z <= 0.0f) {
        ++stats.dropped_invalid;
        continue;
      }
      if (z < min_z || z > max_z) {
        ++stats.dropped_out_of_range;
        continue;
      }
      const Eigen::Vector3f p(static_cast<float>((u - k.cx) * inv_fx * z),
                              static_cast<float>(ray_y * z), z);
      cloud.points.push_back(world_T_camera != nullptr ? (rot * p + trans).eval() : p);
      if (color)
        cloud.colors.push_back({frame.rgb[3 * i], frame.rgb[3 * i + 1], frame.rgb[3 * i + 2]});
    }
  }
  if (stats_out != nullptr) *stats_out = stats;
  return cloud;
}

}  // namespace

Cloud depth_to_camera_cloud(const RgbdFrame& frame, const DepthToCloudOptions& options,
                            CloudStats* stats) {
  return back_project(frame, options, nullptr, stats);
}

Cloud depth_to_world_cloud(const RgbdFrame& frame, const DepthToCloudOptions& options,
                           CloudStats* stats) {
  return back_project(frame, options, &frame.world_T_camera, stats);
}

namespace detail {

pcl::PointCloud<pcl::PointXYZRGB>::Ptr to_pcl(const Cloud& cloud) {
  auto out = pcl::make_shared<pcl::PointCloud<pcl::PointXYZRGB>>();
  out->points.resize(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    pcl::PointXYZRGB& q = out->points[i];
    q.x = cloud.points[i].x();
    q.y = cloud.points[i].y();
    q.z = cloud.points[i].z();
    const Rgb8 c = cloud.has_colors() ? cloud.colors[i] : Rgb8{255, 255, 255};
    q.r = c[0];
    q.g = c[1];
    q.b = c[2];
  }
  out->width = static_cast<std::uint32_t>(out->points.size());
  out->height = 1;
  out->is_dense = true;
  return out;
}

Cloud from_pcl(const pcl::PointCloud<pcl::PointXYZRGB>& cloud) {
  Cloud out;
  out.points.reserve(cloud.size());
  out.colors.reserve(cloud.size());
  for (const pcl::PointXYZRGB& q : cloud.points) {
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) continue;
    out.points.emplace_back(q.x, q.y, q.z);
    out.colors.push_back({q.r, q.g, q.b});
  }
  return out;
}

}  // namespace detail

}  // namespace coseek::perception
