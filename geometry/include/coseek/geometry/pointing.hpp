#pragma once
// Geometry for the person's pointing gestures (thesis 4.4): matching a pointing direction to
// recorded viewpoints (4.4.1), desk clusters and the angles they subtend (4.4.2), pointing rays
// against desk polygons. Polygons are vertex lists in the world plane (either orientation).

#include <algorithm>
#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/angles.hpp"
#include "coseek/geometry/polygon.hpp"

namespace coseek::geometry {

enum class ViewpointKind { kDesk, kFrontier };

// Where the robot stood when it searched a desk or a frontier (thesis 4.4.1).
struct Viewpoint {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  ViewpointKind kind = ViewpointKind::kDesk;
  int id = -1;  // the desk or frontier id
};

struct PointingOptions {
  double margin_rad = 20.0 * kPi / 180.0;  // thesis 4.4.1: 20 degrees left and right
};

struct PointingMatch {
  std::size_t viewpoint = 0;   // index into the viewpoints given
  double deviation_rad = 0.0;  // |pointing - bearing to the viewpoint|
};

// The viewpoint the pointing direction matches (thesis 4.4.1): desk viewpoints when there is at
// least one, otherwise frontier viewpoints; a match when the pointing direction lies within
// margin_rad of the bearing from the person to the viewpoint (bound included); the smallest
// deviation wins (ties: the first). nullopt when nothing matches ("No, I have not searched
// there").
[[nodiscard]] std::optional<PointingMatch> match_pointing(const Eigen::Vector2d& person,
                                                          double pointing_yaw_rad,
                                                          const std::vector<Viewpoint>& viewpoints,
                                                          const PointingOptions& options = {});

// Convex hull (CGAL), counter-clockwise, without collinear points (any order of the points).
[[nodiscard]] Polygon2 convex_hull(const std::vector<Eigen::Vector2d>& points);
// Area of a simple polygon (m^2, positive for either orientation).
[[nodiscard]] double polygon_area(const Polygon2& polygon);
// Smallest distance between two polygons' boundaries, 0 when they overlap.
[[nodiscard]] double polygon_distance(const Polygon2& a, const Polygon2& b);

struct DeskClusterOptions {
  int max_desks = 3;       // thesis 4.4.2: at most 3 desks per cluster
  double max_gap_m = 1.5;  // desks closer than this are "nearby"
};

// A group of nearby desks and the area within their outer vertices (thesis 4.4.2).
struct DeskCluster {
  std::vector<std::size_t> desks;  // indices into the desks given, ascending
  Polygon2 hull;                   // convex hull of all their vertices
  double area_m2 = 0.0;
};

// Every set of 1..max_desks desks connected by the "nearby" relation (each desk within
// max_gap_m of another in the set), ordered by size, then by indices.
[[nodiscard]] std::vector<DeskCluster> desk_clusters(const std::vector<Polygon2>& desks,
                                                     const DeskClusterOptions& options = {});

// The directions a convex polygon subtends from a point outside it; nullopt when the point lies
// inside or on it (every direction then meets it).
[[nodiscard]] std::optional<AngularInterval> subtended_interval(const Eigen::Vector2d& from,
                                                                const Polygon2& convex_polygon);
// Thesis 4.4.2: the pointing direction "hits" the cluster when it lies within the interval the
// hull subtends from the person (or the person stands inside it).
[[nodiscard]] bool pointing_hits(const Eigen::Vector2d& person, double pointing_yaw_rad,
                                 const Polygon2& convex_polygon);

struct RayHit {
  std::size_t desk = 0;  // index into the desks given
  double distance_m = 0.0;
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
};

// The first desk polygon the ray from `origin` along `yaw_rad` meets within max_range_m (a ray
// that only touches a corner, within 1e-9 m, or runs along an edge meets it). A desk containing
// the origin is met at distance 0.
[[nodiscard]] std::optional<RayHit> first_desk_hit(const Eigen::Vector2d& origin, double yaw_rad,
                                                   const std::vector<Polygon2>& desks,
                                                   double max_range_m = 1e9);

}  // namespace coseek::geometry
