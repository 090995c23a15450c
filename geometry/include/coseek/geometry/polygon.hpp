#pragma once
// Polygons in the world plane: vertex lists (any container of Eigen::Vector2d), either
// orientation unless a function says otherwise. Tests, distances, area and centroid; the convex
// hull, the area of a simple polygon and polygon distances (CGAL) are in pointing.hpp.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>

namespace coseek::geometry {

using Polygon2 = std::vector<Eigen::Vector2d>;

// Even-odd rule: whether p lies inside the polygon (any container of Eigen::Vector2d vertices,
// either orientation; a point exactly on an edge may count either way).
template <class Vertices>
[[nodiscard]] bool point_in_polygon(const Vertices& polygon, const Eigen::Vector2d& p) {
  bool in = false;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

// Distance from p to the polygon (m): 0 inside, else to the nearest point of its outline;
// infinity for fewer than 3 vertices.
template <class Vertices>
[[nodiscard]] double point_polygon_distance(const Vertices& polygon, const Eigen::Vector2d& p) {
  const std::size_t n = polygon.size();
  if (n < 3) return std::numeric_limits<double>::infinity();
  if (point_in_polygon(polygon, p)) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Eigen::Vector2d ab = polygon[i] - polygon[j];
    const double t =
        std::clamp((p - polygon[j]).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
    best = std::min(best, (p - (polygon[j] + t * ab)).norm());
  }
  return best;
}

// Distance from p to the polygon's outline (m), inside or out; infinity without vertices.
template <class Vertices>
[[nodiscard]] double distance_to_outline(const Vertices& polygon, const Eigen::Vector2d& p) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, n = polygon.size(); i < n; ++i) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d ab = polygon[(i + 1) % n] - a;
    const double l2 = ab.squaredNorm();
    const double s = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
    d = std::min(d, (a + s * ab - p).norm());
  }
  return d;
}

// Whether p lies left of (or on) every edge of a counter-clockwise convex polygon, within
// `tolerance_m` (false for fewer than 3 vertices; zero-length edges are skipped).
template <class Vertices>
[[nodiscard]] bool inside_convex(const Vertices& polygon, const Eigen::Vector2d& p,
                                 double tolerance_m = 0.0) {
  const std::size_t n = polygon.size();
  if (n < 3) return false;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d e = polygon[(i + 1) % n] - a;
    const double len = e.norm();
    if (len <= 0.0) continue;
    const double cross = (e.x() * (p.y() - a.y()) - e.y() * (p.x() - a.x())) / len;
    if (cross < -tolerance_m) return false;
  }
  return true;
}

// Shoelace area (m^2): positive counter-clockwise, negative clockwise.
template <class Vertices>
[[nodiscard]] double signed_area(const Vertices& polygon) {
  double a = 0.0;
  for (std::size_t i = 0, n = polygon.size(); i < n; ++i) {
    const Eigen::Vector2d& p = polygon[i];
    const Eigen::Vector2d& q = polygon[(i + 1) % n];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

// The polygon counter-clockwise (reversed when it is clockwise).
[[nodiscard]] inline Polygon2 counter_clockwise(Polygon2 polygon) {
  if (signed_area(polygon) < 0.0) std::reverse(polygon.begin(), polygon.end());
  return polygon;
}

// Area centroid of a simple polygon (either orientation); the vertex mean for a degenerate one.
[[nodiscard]] inline Eigen::Vector2d polygon_centroid(const Polygon2& polygon) {
  double a2 = 0.0;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (std::size_t i = 0, n = polygon.size(); i < n; ++i) {
    const Eigen::Vector2d& p = polygon[i];
    const Eigen::Vector2d& q = polygon[(i + 1) % n];
    const double cross = p.x() * q.y() - q.x() * p.y();
    a2 += cross;
    c += (p + q) * cross;
  }
  if (std::abs(a2) < 1e-12) {
    Eigen::Vector2d m = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& p : polygon) m += p;
    return polygon.empty() ? m : Eigen::Vector2d(m / static_cast<double>(polygon.size()));
  }
  return c / (3.0 * a2);
}

}  // namespace coseek::geometry
