#pragma once
// Tabletop detection in a single point cloud without a pose (a real capture, an RGB-D frame):
// estimate "up" from the floor (or, when no floor is visible, from the dominant horizontal-looking
// plane), find the horizontal planes 0.4-1.1 m above the floor, their convex-hull polygons and the
// objects standing on them. PCL does the work inside the .cpp (RANSAC planes, ConvexHull,
// ExtractPolygonalPrismData, EuclideanClusterExtraction); the interface is plain Eigen and std.
//
// Frames:
//   sensor  the cloud's frame, the optical frame (z forward, x right, y down), metres.
//   floor   origin at the camera's foot on the floor, z up (away from the floor), x along the
//           camera's forward direction projected onto the floor, y = z cross x (to the camera's
//           left). Without a visible floor the same construction on the reference plane (the
//           dominant horizontal-looking plane), see TabletopResult::frame.
// Planes are Hessian coefficients (a, b, c, d), a*x + b*y + c*z + d = 0 in the sensor frame, unit
// normal (a, b, c) pointing up; the signed distance of a point above the plane is n.p + d.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coseek/perception/depth_to_cloud.hpp"

namespace coseek::perception {

struct TabletopOptions {
  double voxel_leaf_m = 0.02;  // voxel-grid downsample before the plane search (0 disables)
  double max_range_m = 6.0;    // points farther from the camera are ignored
  // Plane search (RANSAC, seeded: identical results on every run).
  double plane_distance_m = 0.02;  // inlier distance
  int ransac_iterations = 1000;
  int max_planes = 10;                // planes of any orientation searched first
  int max_horizontal_planes = 6;      // then planes normal to up among the remaining points
  int min_plane_points = 150;         // after the voxel grid
  double segment_tolerance_m = 0.05;  // a plane's inliers split into connected segments
  // "Up": a plane counts as horizontal-looking when its normal is within this angle of the
  // camera's -y axis (cameras are usually roughly upright).
  double horizontal_prior_deg = 45.0;
  // The floor: a horizontal-looking plane with the camera this high above it and nearly all
  // points on its upper side.
  double min_camera_height_m = 0.5;
  double max_camera_height_m = 2.5;
  double max_below_floor_fraction = 0.03;  // of all points, farther than below_floor_margin_m
  double below_floor_margin_m = 0.06;
  int min_floor_points = 300;
  // Tables: horizontal planes (normal within max_tilt_deg of up) this high above the floor.
  double max_tilt_deg = 10.0;
  double min_table_height_m = 0.4;
  double max_table_height_m = 1.1;
  double min_table_area_m2 = 0.15;
  // Without a floor: a table must lie at least this far below the camera.
  double min_table_below_camera_m = 0.2;
  // Objects: points 1-30 cm above a table inside its polygon, clustered.
  double object_min_height_m = 0.01;
  double object_max_height_m = 0.3;
  double object_cluster_tolerance_m = 0.04;
  int min_object_points = 15;
  // Per-point labels (for overlays) of the input cloud.
  bool label_points = true;
};

// A plane found by the search, for diagnostics.
struct DetectedPlane {
  Eigen::Vector4d plane_sensor = Eigen::Vector4d::Zero();  // normal towards the camera's -y
  std::size_t inliers = 0;                                 // downsampled points
  double normal_to_up_deg = 0.0;                           // angle of the normal to up
  std::optional<double> height_m;  // of its centroid above the floor, when a floor is known
  std::string role;                // "floor", "table", "reference", "other"
};

struct TabletopObject {
  int id = 0;  // 1-based within its table, largest first
  Eigen::Vector3d centroid_sensor = Eigen::Vector3d::Zero();
  Eigen::Vector3d centroid_floor = Eigen::Vector3d::Zero();
  Eigen::Vector3d min_floor = Eigen::Vector3d::Zero();  // axis-aligned box in the floor frame
  Eigen::Vector3d max_floor = Eigen::Vector3d::Zero();
  double height_m = 0.0;        // highest point above the table plane
  std::size_t point_count = 0;  // downsampled points
  // The downsampled points of the object (sensor frame).
  std::vector<Eigen::Vector3f> points_sensor;
};

struct Tabletop {
  int id = 0;  // 1-based, largest area first
  Eigen::Vector4d plane_sensor = Eigen::Vector4d::Zero();
  double tilt_deg = 0.0;                        // angle between the plane normal and up
  std::vector<Eigen::Vector2d> polygon_floor;   // convex hull, counter-clockwise, floor frame xy
  std::vector<Eigen::Vector3d> polygon_sensor;  // the same vertices in the sensor frame
  double area_m2 = 0.0;
  std::optional<double> top_height_m;     // above the floor (at the polygon's centroid)
  std::string top_height_reason;          // why top_height_m is unset
  double height_above_reference_m = 0.0;  // above the frame's origin plane (floor or reference)
  std::size_t inliers = 0;
  std::vector<TabletopObject> objects;
};

enum class PointKind : std::uint8_t { kNone = 0, kFloor = 1, kTable = 2, kObject = 3 };

struct PointLabel {
  PointKind kind = PointKind::kNone;
  std::int16_t table = -1;   // index into TabletopResult::tables
  std::int16_t object = -1;  // index into that table's objects
};

struct TabletopResult {
  // Up in the sensor frame; zero when no horizontal-looking plane was found.
  Eigen::Vector3d up_sensor = Eigen::Vector3d::Zero();
  std::string up_source;  // "floor", "dominant_horizontal_plane" or "none"
  std::optional<Eigen::Vector4d> floor_plane_sensor;
  std::optional<double> camera_height_m;  // above the floor
  std::string floor_reason;               // why floor_plane_sensor is unset
  // Frame of the 2D polygons and floor-frame coordinates: "floor", "reference_plane" (no floor:
  // the same construction on the dominant horizontal plane) or "sensor" (no up at all).
  std::string frame;
  Eigen::Isometry3d floor_T_sensor = Eigen::Isometry3d::Identity();
  std::vector<DetectedPlane> planes;
  std::vector<Tabletop> tables;
  std::vector<std::string> reasons;  // why no table (or fewer) was found
  std::size_t points_in = 0;
  std::size_t points_nonfinite = 0;
  std::size_t points_used = 0;     // after range limit and voxel grid
  std::vector<PointLabel> labels;  // one per input point when options.label_points
};

// Detects tabletops in `sensor_cloud` (sensor frame). `organized` clouds are width x height in
// row-major order (index = v * width + u) and may hold NaN points; unorganized ones are any list.
// Throws coseek::Error when an organized cloud's size is not width * height, when the cloud has
// no finite point, or on invalid options. Deterministic: identical input gives identical output.
[[nodiscard]] TabletopResult detect_tabletops(const Cloud& sensor_cloud, bool organized, int width,
                                              int height, const TabletopOptions& options = {});

// Throws coseek::Error naming the first invalid option.
void validate(const TabletopOptions& options);

// desks.json text (see docs/detect_cloud.md): desks with polygons in the result's frame, up,
// floor, planes, reasons. Numbers rounded to 0.1 mm / 1e-6; identical results give identical text.
[[nodiscard]] std::string tabletops_to_json(const TabletopResult& result,
                                            const std::string& source_name);

// An overlay picture (PNG bytes): for an organized cloud with colours the image with the floor,
// the tables and the objects tinted and outlined; otherwise a top-down plot in the floor frame.
[[nodiscard]] std::string render_tabletop_overlay_png(const Cloud& sensor_cloud, bool organized,
                                                      int width, int height,
                                                      const TabletopResult& result);

}  // namespace coseek::perception
