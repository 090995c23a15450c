#pragma once
// Private: conversions between the public Cloud and PCL's cloud type for the filter pipeline.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "coseek/perception/depth_to_cloud.hpp"

namespace coseek::perception::detail {

// A dense, unorganised PCL cloud (width = size, height 1); white where there is no colour.
[[nodiscard]] pcl::PointCloud<pcl::PointXYZRGB>::Ptr to_pcl(const Cloud& cloud);
// Back to a Cloud, dropping non-finite points.
[[nodiscard]] Cloud from_pcl(const pcl::PointCloud<pcl::PointXYZRGB>& cloud);

}  // namespace coseek::perception::detail
