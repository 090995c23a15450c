#include "coseek/perception/tabletop.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/Eigenvalues>

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/extract_polygonal_prism_data.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/surface/convex_hull.h>

#include "coseek/core/error.hpp"
#include "coseek/geometry/pointing.hpp"

namespace coseek::perception {

namespace {

using PointT = pcl::PointXYZ;
using PclCloud = pcl::PointCloud<PointT>;

constexpr double kPi = 3.14159265358979323846;

double deg(double rad) { return rad * 180.0 / kPi; }
double rad(double d) { return d * kPi / 180.0; }

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return deg(std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)));
}

double signed_distance(const Eigen::Vector4d& plane, const Eigen::Vector3d& p) {
  return plane.head<3>().dot(p) + plane[3];
}

// Unit normal, oriented so that it points towards `towards` (a direction).
Eigen::Vector4d normalized_plane(const std::vector<float>& c, const Eigen::Vector3d& towards) {
  Eigen::Vector4d plane(c[0], c[1], c[2], c[3]);
  plane /= plane.head<3>().norm();
  if (plane.head<3>().dot(towards) < 0.0) plane = -plane;
  return plane;
}

struct Segment {
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();
  std::vector<int> indices;  // into the downsampled cloud
  std::size_t plane_index = 0;
};

struct PlaneFit {
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();
  std::vector<int> indices;
};

// One RANSAC plane among `candidates` of `cloud`; empty indices when none is large enough.
// `axis` set: only planes whose normal is within eps_deg of it (SACMODEL_PERPENDICULAR_PLANE).
PlaneFit fit_plane(const PclCloud::ConstPtr& cloud, const std::vector<int>& candidates,
                   const TabletopOptions& o, const Eigen::Vector3d* axis, double eps_deg) {
  PlaneFit fit;
  if (static_cast<int>(candidates.size()) < o.min_plane_points) return fit;
  // A fresh segmenter per call: PCL seeds its sampler with a fixed seed (12345) when not asked
  // for random seeding, so every run draws the same samples.
  pcl::SACSegmentation<PointT> seg;
  seg.setOptimizeCoefficients(true);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(o.plane_distance_m);
  seg.setMaxIterations(o.ransac_iterations);
  if (axis != nullptr) {
    seg.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
    seg.setAxis(axis->cast<float>());
    seg.setEpsAngle(rad(eps_deg));
  } else {
    seg.setModelType(pcl::SACMODEL_PLANE);
  }
  seg.setInputCloud(cloud);
  auto idx = std::make_shared<pcl::Indices>(candidates.begin(), candidates.end());
  seg.setIndices(idx);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  seg.segment(inliers, coefficients);
  if (static_cast<int>(inliers.indices.size()) < o.min_plane_points ||
      coefficients.values.size() != 4)
    return fit;
  fit.plane = normalized_plane(coefficients.values, Eigen::Vector3d(0.0, -1.0, 0.0));
  fit.indices.assign(inliers.indices.begin(), inliers.indices.end());
  std::sort(fit.indices.begin(), fit.indices.end());
  return fit;
}

std::vector<int> remove_indices(const std::vector<int>& from, const std::vector<int>& sorted_out) {
  std::vector<int> kept;
  kept.reserve(from.size());
  std::set_difference(from.begin(), from.end(), sorted_out.begin(), sorted_out.end(),
                      std::back_inserter(kept));
  return kept;
}

// Connected pieces of `indices` (Euclidean clustering), largest first.
std::vector<std::vector<int>> euclidean_clusters(const PclCloud::ConstPtr& cloud,
                                                 const std::vector<int>& indices,
                                                 double tolerance_m, int min_points) {
  std::vector<std::vector<int>> out;
  if (indices.empty()) return out;
  auto tree = std::make_shared<pcl::search::KdTree<PointT>>();
  tree->setInputCloud(cloud, std::make_shared<pcl::Indices>(indices.begin(), indices.end()));
  pcl::EuclideanClusterExtraction<PointT> ec;
  ec.setClusterTolerance(tolerance_m);
  ec.setMinClusterSize(std::max(1, min_points));
  ec.setMaxClusterSize(std::numeric_limits<int>::max());
  ec.setSearchMethod(tree);
  ec.setInputCloud(cloud);
  ec.setIndices(std::make_shared<pcl::Indices>(indices.begin(), indices.end()));
  std::vector<pcl::PointIndices> clusters;
  ec.extract(clusters);
  for (const auto& c : clusters) {
    std::vector<int> v(c.indices.begin(), c.indices.end());
    std::sort(v.begin(), v.end());
    out.push_back(std::move(v));
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    if (a.size() != b.size()) return a.size() > b.size();
    return a.front() < b.front();
  });
  return out;
}

// Builds floor_T_sensor: origin at the camera's foot on `plane`, z = plane normal, x = the
// camera's forward axis projected onto the plane.
Eigen::Isometry3d floor_frame(const Eigen::Vector4d& plane) {
  const Eigen::Vector3d z = plane.head<3>();
  const Eigen::Vector3d foot = -plane[3] * z;  // closest point of the plane to the camera
  Eigen::Vector3d x = Eigen::Vector3d::UnitZ() - z * z.z();
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX() - z * z.x();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.row(0) = x;
  r.row(1) = y;
  r.row(2) = z;
  Eigen::Isometry3d floor_T_sensor = Eigen::Isometry3d::Identity();
  floor_T_sensor.linear() = r;
  floor_T_sensor.translation() = -r * foot;
  return floor_T_sensor;
}

double polygon_area(const std::vector<Eigen::Vector2d>& poly) {
  double a = 0.0;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++)
    a += poly[j].x() * poly[i].y() - poly[i].x() * poly[j].y();
  return 0.5 * a;
}

Eigen::Vector3d to3(const PointT& p) { return Eigen::Vector3d(p.x, p.y, p.z); }

// Least-squares plane through cloud[indices] (smallest principal axis), normal towards `towards`.
Eigen::Vector4d fit_least_squares(const PclCloud& cloud, const std::vector<int>& indices,
                                  const Eigen::Vector3d& towards) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int j : indices) mean += to3(cloud[j]);
  mean /= static_cast<double>(indices.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int j : indices) {
    const Eigen::Vector3d d = to3(cloud[j]) - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d n = eig.eigenvectors().col(0).normalized();
  if (n.dot(towards) < 0.0) n = -n;
  return Eigen::Vector4d(n.x(), n.y(), n.z(), -n.dot(mean));
}

// The frame tables are measured in: up and the reference plane (the floor when one is seen).
struct Reference {
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();  // sensor frame, normal = up
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  bool is_floor = false;
  Eigen::Isometry3d floor_T_sensor = Eigen::Isometry3d::Identity();
  std::string floor_reason;  // why there is no floor (used when !is_floor)
};

// What the search for table tops found, in the order found.
struct TableSearch {
  std::vector<Tabletop> tables;
  std::vector<std::vector<int>> inliers;  // per table, into the downsampled cloud
  int horizontal_candidates = 0;
  int rejected_height = 0;
  int rejected_area = 0;
};

enum class SegmentVerdict { kSkipped, kWrongHeight, kTooSmall, kTable };

Eigen::Vector3d camera_up_prior() { return Eigen::Vector3d(0.0, -1.0, 0.0); }

// A plane counts as horizontal-looking when its normal is near the camera's up (-y).
bool horizontal_looking(const Eigen::Vector4d& plane, const TabletopOptions& o) {
  return angle_deg(plane.head<3>(), camera_up_prior()) <= o.horizontal_prior_deg;
}

// Fraction of the cloud farther than below_floor_margin_m below `plane`.
double below_fraction(const PclCloud& cloud, const Eigen::Vector4d& plane,
                      const TabletopOptions& o) {
  std::size_t below = 0;
  for (const auto& p : cloud.points)
    if (signed_distance(plane, to3(p)) < -o.below_floor_margin_m) ++below;
  return static_cast<double>(below) / static_cast<double>(std::max<std::size_t>(1, cloud.size()));
}

std::string no_floor_reason(const TabletopOptions& o) {
  return "no horizontal-looking plane with the camera " +
         std::to_string(o.min_camera_height_m).substr(0, 4) + "-" +
         std::to_string(o.max_camera_height_m).substr(0, 4) + " m above it and nothing below it";
}

// Throws when an organized cloud's size is not width * height.
void check_organized(const Cloud& sensor_cloud, bool organized, int width, int height) {
  if (!organized) return;
  if (width <= 0 || height <= 0 ||
      static_cast<std::size_t>(width) * static_cast<std::size_t>(height) != sensor_cloud.size())
    throw Error("tabletop detection: an organized cloud needs width * height points (" +
                std::to_string(width) + " x " + std::to_string(height) + " given for " +
                std::to_string(sensor_cloud.size()) + " points)");
}

// The points the search works on: finite, within max_range_m, then the voxel grid. Sets
// r.points_nonfinite and r.points_used; throws when no point is finite.
PclCloud::ConstPtr usable_points(const Cloud& sensor_cloud, const TabletopOptions& o,
                                 TabletopResult& r) {
  auto raw = std::make_shared<PclCloud>();
  raw->reserve(sensor_cloud.size());
  for (const auto& p : sensor_cloud.points) {
    if (!p.allFinite()) {
      ++r.points_nonfinite;
      continue;
    }
    if (p.norm() > o.max_range_m) continue;
    raw->push_back(PointT(p.x(), p.y(), p.z()));
  }
  if (r.points_nonfinite == sensor_cloud.size())
    throw Error("tabletop detection: the cloud has no finite point (" +
                std::to_string(sensor_cloud.size()) + " points, all NaN or infinite)");
  PclCloud::Ptr cloud = raw;
  if (o.voxel_leaf_m > 0.0 && !raw->empty()) {
    cloud = std::make_shared<PclCloud>();
    pcl::VoxelGrid<PointT> grid;
    grid.setInputCloud(raw);
    const float leaf = static_cast<float>(o.voxel_leaf_m);
    grid.setLeafSize(leaf, leaf, leaf);
    grid.filter(*cloud);
  }
  r.points_used = cloud->size();
  return cloud;
}

// Up to `max_count` planes among `remaining`, largest first, appended to `fits`; their inliers
// leave `remaining`. `axis`: as fit_plane.
void extract_planes(const PclCloud::ConstPtr& cloud, const TabletopOptions& o, int max_count,
                    const Eigen::Vector3d* axis, double eps_deg, std::vector<int>& remaining,
                    std::vector<PlaneFit>& fits) {
  for (int k = 0; k < max_count; ++k) {
    PlaneFit fit = fit_plane(cloud, remaining, o, axis, eps_deg);
    if (fit.indices.empty()) break;
    remaining = remove_indices(remaining, fit.indices);
    fits.push_back(std::move(fit));
  }
}

// The floor: the lowest horizontal-looking plane with the camera min..max_camera_height_m above
// it, enough inliers and (nearly) nothing below it.
std::optional<std::size_t> find_floor(const std::vector<PlaneFit>& fits, const PclCloud& cloud,
                                      const TabletopOptions& o) {
  std::optional<std::size_t> floor_fit;
  for (std::size_t i = 0; i < fits.size(); ++i) {
    const Eigen::Vector4d& pl = fits[i].plane;
    const double cam_h = pl[3];
    if (!horizontal_looking(pl, o) || cam_h < o.min_camera_height_m ||
        cam_h > o.max_camera_height_m ||
        static_cast<int>(fits[i].indices.size()) < o.min_floor_points)
      continue;
    if (below_fraction(cloud, pl, o) > o.max_below_floor_fraction) continue;
    if (!floor_fit || cam_h > fits[*floor_fit].plane[3]) floor_fit = i;
  }
  return floor_fit;
}

// The plane that gives up: the floor, else the largest horizontal-looking plane. Sets r.up_source.
std::optional<std::size_t> choose_reference(const std::vector<PlaneFit>& fits,
                                            const std::optional<std::size_t>& floor_fit,
                                            const TabletopOptions& o, TabletopResult& r) {
  if (floor_fit) {
    r.up_source = "floor";
    return floor_fit;
  }
  std::optional<std::size_t> reference_fit;
  for (std::size_t i = 0; i < fits.size() && !reference_fit; ++i)
    if (horizontal_looking(fits[i].plane, o)) reference_fit = i;
  r.up_source = reference_fit ? "dominant_horizontal_plane" : "none";
  return reference_fit;
}

// The result when up is unknown: the planes found, in the sensor frame, and no table.
void report_no_up(const std::vector<PlaneFit>& fits, const std::string& floor_reason,
                  std::size_t input_points, const TabletopOptions& o, TabletopResult& r) {
  r.frame = "sensor";
  r.floor_reason = floor_reason;
  r.reasons.push_back("no horizontal-looking plane (normal within " +
                      std::to_string(static_cast<int>(o.horizontal_prior_deg)) +
                      " deg of the camera's up) was found: up is unknown, no table");
  for (const auto& f : fits) {
    DetectedPlane d;
    d.plane_sensor = f.plane;
    d.inliers = f.indices.size();
    d.normal_to_up_deg = angle_deg(f.plane.head<3>(), camera_up_prior());
    d.role = "other";
    r.planes.push_back(d);
  }
  if (o.label_points) r.labels.assign(input_points, PointLabel{});
}

// Up, the floor frame and (with a floor) the floor plane and camera height into `r`.
Reference set_frame(const Eigen::Vector4d& reference_plane, bool is_floor,
                    const std::string& floor_reason, TabletopResult& r) {
  Reference ref;
  ref.plane = reference_plane;
  ref.up = reference_plane.head<3>();
  ref.is_floor = is_floor;
  ref.floor_reason = floor_reason;
  r.up_sensor = ref.up;
  r.floor_T_sensor = floor_frame(reference_plane);
  ref.floor_T_sensor = r.floor_T_sensor;
  if (is_floor) {
    r.floor_plane_sensor = reference_plane;
    r.camera_height_m = reference_plane[3];
    r.frame = "floor";
  } else {
    r.floor_reason = floor_reason;
    r.frame = "reference_plane";
  }
  return ref;
}

// One DetectedPlane per fit (role set later); with a floor, the centroid's height above it.
void describe_planes(const std::vector<PlaneFit>& fits, const PclCloud& cloud, const Reference& ref,
                     TabletopResult& r) {
  for (const PlaneFit& fit : fits) {
    DetectedPlane d;
    d.plane_sensor = fit.plane;
    d.inliers = fit.indices.size();
    d.normal_to_up_deg = angle_deg(fit.plane.head<3>(), ref.up);
    if (ref.is_floor) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int j : fit.indices) c += to3(cloud[j]);
      c /= static_cast<double>(fit.indices.size());
      d.height_m = signed_distance(ref.plane, c);
    }
    r.planes.push_back(d);
  }
}

// A RANSAC plane within the tilt tolerance may slice through several surfaces: the points of
// `seg` within plane_distance_m of the segment's median height above `reference_plane` (in the
// order of `seg`). `h_ref` gets that median (the upper one for an even count).
std::vector<int> level_part(const PclCloud& cloud, const std::vector<int>& seg,
                            const Eigen::Vector4d& reference_plane, double plane_distance_m,
                            double& h_ref) {
  std::vector<double> heights;
  heights.reserve(seg.size());
  for (int j : seg) heights.push_back(signed_distance(reference_plane, to3(cloud[j])));
  std::vector<double> sorted_heights = heights;
  std::nth_element(sorted_heights.begin(),
                   sorted_heights.begin() + static_cast<long>(sorted_heights.size() / 2),
                   sorted_heights.end());
  h_ref = sorted_heights[sorted_heights.size() / 2];
  std::vector<int> level;
  for (std::size_t k = 0; k < seg.size(); ++k)
    if (std::abs(heights[k] - h_ref) <= plane_distance_m) level.push_back(seg[k]);
  return level;
}

// The polygon: convex hull of cloud[seg] projected onto `plane`, into t.polygon_sensor and
// t.polygon_floor (counter-clockwise in the floor frame). Returns the floor-frame area, none when
// the hull has fewer than 3 vertices.
std::optional<double> hull_polygon(const PclCloud& cloud, const std::vector<int>& seg,
                                   const Eigen::Vector4d& plane,
                                   const Eigen::Isometry3d& floor_T_sensor, Tabletop& t) {
  auto projected = std::make_shared<PclCloud>();
  projected->reserve(seg.size());
  for (int j : seg) {
    const Eigen::Vector3d p = to3(cloud[j]);
    const Eigen::Vector3d q = p - signed_distance(plane, p) * plane.head<3>();
    projected->push_back(PointT(q.x(), q.y(), q.z()));
  }
  pcl::ConvexHull<PointT> hull;
  hull.setInputCloud(projected);
  hull.setDimension(2);
  PclCloud hull_points;
  hull.reconstruct(hull_points);
  if (hull_points.size() < 3) return std::nullopt;
  for (const auto& hp : hull_points) {
    const Eigen::Vector3d ps = to3(hp);
    t.polygon_sensor.push_back(ps);
    t.polygon_floor.push_back((floor_T_sensor * ps).head<2>());
  }
  double area = polygon_area(t.polygon_floor);
  if (area < 0.0) {
    std::reverse(t.polygon_floor.begin(), t.polygon_floor.end());
    std::reverse(t.polygon_sensor.begin(), t.polygon_sensor.end());
    area = -area;
  }
  return area;
}

// The table test of one horizontal segment: its level part, refitted (least squares), at table
// height, with a polygon of at least min_table_area_m2. On kTable `t` is the table and `seg` its
// level part.
SegmentVerdict examine_segment(const PclCloud& cloud, const Reference& ref,
                               const TabletopOptions& o, std::vector<int>& seg, Tabletop& t) {
  double h_ref = 0.0;
  std::vector<int> level = level_part(cloud, seg, ref.plane, o.plane_distance_m, h_ref);
  if (static_cast<int>(level.size()) < o.min_plane_points) return SegmentVerdict::kSkipped;
  seg = std::move(level);
  const Eigen::Vector4d pl = fit_least_squares(cloud, seg, ref.up);
  const double tilt = angle_deg(pl.head<3>(), ref.up);
  if (tilt > o.max_tilt_deg) return SegmentVerdict::kSkipped;
  const double below_camera = signed_distance(pl, Eigen::Vector3d::Zero());
  if (ref.is_floor) {
    if (h_ref < o.min_table_height_m || h_ref > o.max_table_height_m)
      return SegmentVerdict::kWrongHeight;
  } else if (below_camera < o.min_table_below_camera_m) {
    return SegmentVerdict::kWrongHeight;
  }
  const std::optional<double> area = hull_polygon(cloud, seg, pl, ref.floor_T_sensor, t);
  if (!area) return SegmentVerdict::kSkipped;
  t.plane_sensor = pl;
  t.tilt_deg = tilt;
  t.inliers = seg.size();
  // The area on the plane itself (the floor-frame projection shrinks it by cos(tilt)).
  t.area_m2 = *area / std::cos(rad(tilt));
  if (t.area_m2 < o.min_table_area_m2) return SegmentVerdict::kTooSmall;
  t.height_above_reference_m = h_ref;
  if (ref.is_floor) {
    t.top_height_m = t.height_above_reference_m;
  } else {
    t.top_height_reason = "no floor visible: " + ref.floor_reason;
  }
  return SegmentVerdict::kTable;
}

// Table candidates: the connected segments of every horizontal plane but the floor, each through
// examine_segment. Planes that give a table get the role "table".
TableSearch search_tables(const std::vector<PlaneFit>& fits,
                          const std::optional<std::size_t>& floor_fit,
                          const PclCloud::ConstPtr& cloud, const Reference& ref,
                          const TabletopOptions& o, std::vector<std::string>& roles) {
  TableSearch s;
  for (std::size_t i = 0; i < fits.size(); ++i) {
    if (floor_fit && i == *floor_fit) continue;
    if (angle_deg(fits[i].plane.head<3>(), ref.up) > o.max_tilt_deg) continue;
    for (auto& seg :
         euclidean_clusters(cloud, fits[i].indices, o.segment_tolerance_m, o.min_plane_points)) {
      ++s.horizontal_candidates;
      Tabletop t;
      switch (examine_segment(*cloud, ref, o, seg, t)) {
        case SegmentVerdict::kSkipped:
          break;
        case SegmentVerdict::kWrongHeight:
          ++s.rejected_height;
          break;
        case SegmentVerdict::kTooSmall:
          ++s.rejected_area;
          break;
        case SegmentVerdict::kTable:
          s.tables.push_back(std::move(t));
          s.inliers.push_back(std::move(seg));
          roles[i] = "table";
          break;
      }
    }
  }
  return s;
}

// The tables into r.tables, largest first (ties: in the order found) with ids 1, 2, ...;
// s.inliers reordered alike.
void number_tables(TableSearch& s, TabletopResult& r) {
  std::vector<std::size_t> order(s.tables.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return s.tables[a].area_m2 > s.tables[b].area_m2;
  });
  for (std::size_t k = 0; k < order.size(); ++k) {
    r.tables.push_back(std::move(s.tables[order[k]]));
    r.tables.back().id = static_cast<int>(k) + 1;
  }
  std::vector<std::vector<int>> sorted_inliers;
  for (std::size_t k : order) sorted_inliers.push_back(std::move(s.inliers[k]));
  s.inliers = std::move(sorted_inliers);
}

// Why no table was found, into r.reasons.
void explain_no_table(const TableSearch& s, bool is_floor, const TabletopOptions& o,
                      TabletopResult& r) {
  if (s.horizontal_candidates == 0) {
    r.reasons.push_back("no horizontal plane (normal within " +
                        std::to_string(static_cast<int>(o.max_tilt_deg)) +
                        " deg of up) apart from the " + (is_floor ? "floor" : "reference plane"));
  }
  if (s.rejected_height > 0) {
    r.reasons.push_back(
        std::to_string(s.rejected_height) + " horizontal surface(s) outside " +
        (is_floor ? "the table height band above the floor" : "the region below the camera"));
  }
  if (s.rejected_area > 0) {
    r.reasons.push_back(std::to_string(s.rejected_area) +
                        " horizontal surface(s) at table height smaller than the minimum area");
  }
  r.reasons.push_back("no table found");
}

// Points object_min..max_height_m above table `t` inside its polygon (ascending), without the
// points of any table's surface.
std::vector<int> points_above(const PclCloud::ConstPtr& cloud, const Tabletop& t,
                              const std::vector<std::vector<int>>& table_inliers,
                              const TabletopOptions& o) {
  auto hull_cloud = std::make_shared<PclCloud>();
  for (const auto& v : t.polygon_sensor) hull_cloud->push_back(PointT(v.x(), v.y(), v.z()));
  pcl::ExtractPolygonalPrismData<PointT> prism;
  prism.setInputCloud(cloud);
  prism.setInputPlanarHull(hull_cloud);
  prism.setHeightLimits(o.object_min_height_m, o.object_max_height_m);
  // The camera (sensor origin) is above every table: normals point towards it.
  prism.setViewPoint(0.0f, 0.0f, 0.0f);
  pcl::PointIndices above;
  prism.segment(above);
  std::vector<int> candidates(above.indices.begin(), above.indices.end());
  std::sort(candidates.begin(), candidates.end());
  // Keep only points that no plane claimed as another table's surface.
  for (const auto& inl : table_inliers) candidates = remove_indices(candidates, inl);
  return candidates;
}

// The object of cluster cloud[cl] standing on `table_plane`: its points, centroid, floor-frame
// box and height above the plane.
TabletopObject make_object(const PclCloud& cloud, const std::vector<int>& cl, int id,
                           const Eigen::Vector4d& table_plane,
                           const Eigen::Isometry3d& floor_T_sensor) {
  TabletopObject obj;
  obj.id = id;
  obj.point_count = cl.size();
  obj.min_floor = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  obj.max_floor = -obj.min_floor;
  for (int j : cl) {
    const Eigen::Vector3d p = to3(cloud[j]);
    obj.points_sensor.push_back(p.cast<float>());
    obj.centroid_sensor += p;
    const Eigen::Vector3d pf = floor_T_sensor * p;
    obj.min_floor = obj.min_floor.cwiseMin(pf);
    obj.max_floor = obj.max_floor.cwiseMax(pf);
    obj.height_m = std::max(obj.height_m, signed_distance(table_plane, p));
  }
  obj.centroid_sensor /= static_cast<double>(cl.size());
  obj.centroid_floor = floor_T_sensor * obj.centroid_sensor;
  return obj;
}

// Per-point labels of the input cloud: table surface, object (nearest object point within
// 1.5 object_cluster_tolerance_m, on the same table), floor, or none.
void label_input_points(const Cloud& sensor_cloud, const TabletopOptions& o, TabletopResult& r) {
  r.labels.assign(sensor_cloud.size(), PointLabel{});
  auto object_cloud = std::make_shared<PclCloud>();
  std::vector<std::pair<std::int16_t, std::int16_t>> object_of;
  for (std::size_t ti = 0; ti < r.tables.size(); ++ti)
    for (std::size_t oi = 0; oi < r.tables[ti].objects.size(); ++oi)
      for (const auto& p : r.tables[ti].objects[oi].points_sensor) {
        object_cloud->push_back(PointT(p.x(), p.y(), p.z()));
        object_of.emplace_back(static_cast<std::int16_t>(ti), static_cast<std::int16_t>(oi));
      }
  pcl::KdTreeFLANN<PointT> tree;
  if (!object_cloud->empty()) tree.setInputCloud(object_cloud);
  const double near_plane = 1.5 * o.plane_distance_m;
  const float object_radius = static_cast<float>(1.5 * o.object_cluster_tolerance_m);
  pcl::Indices nn(1);
  std::vector<float> nn_d2(1);
  for (std::size_t i = 0; i < sensor_cloud.size(); ++i) {
    const Eigen::Vector3f& pf = sensor_cloud.points[i];
    if (!pf.allFinite() || pf.norm() > o.max_range_m) continue;
    const Eigen::Vector3d p = pf.cast<double>();
    PointLabel& label = r.labels[i];
    const Eigen::Vector2d xy = (r.floor_T_sensor * p).head<2>();
    for (std::size_t ti = 0; ti < r.tables.size() && label.kind == PointKind::kNone; ++ti) {
      const Tabletop& t = r.tables[ti];
      const double h = signed_distance(t.plane_sensor, p);
      if (h < -near_plane || h > o.object_max_height_m) continue;
      if (!geometry::point_in_polygon(t.polygon_floor, xy)) continue;
      if (h <= near_plane) {
        label.kind = PointKind::kTable;
        label.table = static_cast<std::int16_t>(ti);
      } else if (!object_cloud->empty() &&
                 tree.nearestKSearch(PointT(pf.x(), pf.y(), pf.z()), 1, nn, nn_d2) == 1 &&
                 nn_d2[0] <= object_radius * object_radius &&
                 object_of[nn[0]].first == static_cast<std::int16_t>(ti)) {
        label.kind = PointKind::kObject;
        label.table = object_of[nn[0]].first;
        label.object = object_of[nn[0]].second;
      }
    }
    if (label.kind == PointKind::kNone && r.floor_plane_sensor &&
        std::abs(signed_distance(*r.floor_plane_sensor, p)) <= near_plane)
      label.kind = PointKind::kFloor;
  }
}

}  // namespace

void validate(const TabletopOptions& o) {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw Error(std::string("tabletop options: ") + what);
  };
  require(o.voxel_leaf_m >= 0.0, "voxel_leaf_m must be >= 0 (0 disables it)");
  require(o.max_range_m > 0.0, "max_range_m must be > 0");
  require(o.plane_distance_m > 0.0, "plane_distance_m must be > 0");
  require(o.ransac_iterations >= 1, "ransac_iterations must be >= 1");
  require(o.max_planes >= 1, "max_planes must be >= 1");
  require(o.max_horizontal_planes >= 0, "max_horizontal_planes must be >= 0");
  require(o.min_plane_points >= 3, "min_plane_points must be >= 3");
  require(o.segment_tolerance_m > 0.0, "segment_tolerance_m must be > 0");
  require(o.horizontal_prior_deg > 0.0 && o.horizontal_prior_deg <= 90.0,
          "horizontal_prior_deg must be in (0, 90]");
  require(o.max_camera_height_m > o.min_camera_height_m,
          "max_camera_height_m must exceed min_camera_height_m");
  require(o.max_tilt_deg > 0.0 && o.max_tilt_deg < 90.0, "max_tilt_deg must be in (0, 90)");
  require(o.max_table_height_m > o.min_table_height_m,
          "max_table_height_m must exceed min_table_height_m");
  require(o.min_table_area_m2 >= 0.0, "min_table_area_m2 must be >= 0");
  require(o.object_max_height_m > o.object_min_height_m,
          "object_max_height_m must exceed object_min_height_m");
  require(o.object_cluster_tolerance_m > 0.0, "object_cluster_tolerance_m must be > 0");
  require(o.min_object_points >= 1, "min_object_points must be >= 1");
}

TabletopResult detect_tabletops(const Cloud& sensor_cloud, bool organized, int width, int height,
                                const TabletopOptions& o) {
  validate(o);
  check_organized(sensor_cloud, organized, width, height);
  TabletopResult r;
  r.points_in = sensor_cloud.size();
  const PclCloud::ConstPtr cloud = usable_points(sensor_cloud, o, r);

  // 1. Planes of any orientation, largest first.
  std::vector<int> remaining(cloud->size());
  std::iota(remaining.begin(), remaining.end(), 0);
  std::vector<PlaneFit> fits;
  extract_planes(cloud, o, o.max_planes, nullptr, 0.0, remaining, fits);

  // 2. The floor.
  const std::optional<std::size_t> floor_fit = find_floor(fits, *cloud, o);
  const std::string floor_reason = no_floor_reason(o);

  // 3. Up: the floor normal, else the largest horizontal-looking plane's.
  const std::optional<std::size_t> reference_fit = choose_reference(fits, floor_fit, o, r);
  if (!reference_fit) {
    report_no_up(fits, floor_reason, sensor_cloud.size(), o, r);
    return r;
  }
  const Reference ref =
      set_frame(fits[*reference_fit].plane, floor_fit.has_value(), floor_reason, r);

  // 4. More planes normal to up among the points left (small desk tops missed above).
  extract_planes(cloud, o, o.max_horizontal_planes, &ref.up, o.max_tilt_deg, remaining, fits);

  // 5. Table candidates: horizontal segments at table height.
  describe_planes(fits, *cloud, ref, r);
  std::vector<std::string> roles(fits.size(), "other");
  if (floor_fit)
    roles[*floor_fit] = "floor";
  else
    roles[*reference_fit] = "reference";
  TableSearch found = search_tables(fits, floor_fit, cloud, ref, o, roles);
  number_tables(found, r);
  for (std::size_t i = 0; i < fits.size(); ++i) r.planes[i].role = roles[i];
  if (r.tables.empty()) explain_no_table(found, ref.is_floor, o, r);

  // 6. Objects on each table: points 1-30 cm above it inside its polygon, clustered.
  for (Tabletop& t : r.tables) {
    const std::vector<int> candidates = points_above(cloud, t, found.inliers, o);
    int oid = 0;
    for (const auto& cl :
         euclidean_clusters(cloud, candidates, o.object_cluster_tolerance_m, o.min_object_points))
      t.objects.push_back(make_object(*cloud, cl, ++oid, t.plane_sensor, r.floor_T_sensor));
  }

  // 7. Per-point labels of the input cloud.
  if (o.label_points) label_input_points(sensor_cloud, o, r);
  return r;
}

}  // namespace coseek::perception
