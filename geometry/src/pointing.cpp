// Pointing geometry (thesis 4.4) with CGAL: convex hulls, ray / segment intersections and
// point-in-polygon tests with exact predicates.

#include "coseek/geometry/pointing.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2_algorithms.h>
#include <CGAL/convex_hull_2.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <set>

#include "coseek/core/error.hpp"

namespace coseek::geometry {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P2 = K::Point_2;

P2 to_cgal(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }
Eigen::Vector2d from_cgal(const P2& p) { return {CGAL::to_double(p.x()), CGAL::to_double(p.y())}; }

std::vector<P2> to_cgal(const Polygon2& poly) {
  std::vector<P2> out;
  out.reserve(poly.size());
  for (const auto& p : poly) out.push_back(to_cgal(p));
  return out;
}

// Inside or on the boundary of a simple polygon.
bool inside_or_on(const std::vector<P2>& poly, const P2& p) {
  if (poly.size() < 3) return false;
  return CGAL::bounded_side_2(poly.begin(), poly.end(), p, K()) != CGAL::ON_UNBOUNDED_SIDE;
}

double segment_distance(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                        const Eigen::Vector2d& c, const Eigen::Vector2d& d) {
  return std::sqrt(CGAL::to_double(CGAL::squared_distance(K::Segment_2(to_cgal(a), to_cgal(b)),
                                                          K::Segment_2(to_cgal(c), to_cgal(d)))));
}

}  // namespace

std::optional<PointingMatch> match_pointing(const Eigen::Vector2d& person, double pointing_yaw_rad,
                                            const std::vector<Viewpoint>& viewpoints,
                                            const PointingOptions& options) {
  const bool any_desk = std::any_of(viewpoints.begin(), viewpoints.end(), [](const Viewpoint& v) {
    return v.kind == ViewpointKind::kDesk;
  });
  const ViewpointKind kind = any_desk ? ViewpointKind::kDesk : ViewpointKind::kFrontier;
  std::optional<PointingMatch> best;
  for (std::size_t k = 0; k < viewpoints.size(); ++k) {
    const Viewpoint& v = viewpoints[k];
    if (v.kind != kind) continue;
    if ((v.position - person).norm() < 1e-9) continue;  // no direction to a viewpoint underfoot
    const double dev = std::abs(angle_difference(pointing_yaw_rad, bearing(person, v.position)));
    if (dev > options.margin_rad + 1e-12) continue;
    if (!best || dev < best->deviation_rad) best = PointingMatch{k, dev};
  }
  return best;
}

Polygon2 convex_hull(const std::vector<Eigen::Vector2d>& points) {
  std::vector<P2> in, out;
  in.reserve(points.size());
  for (const auto& p : points) {
    if (std::isfinite(p.x()) && std::isfinite(p.y())) in.push_back(to_cgal(p));
  }
  CGAL::convex_hull_2(in.begin(), in.end(), std::back_inserter(out), K());
  Polygon2 hull;
  for (const auto& p : out) hull.push_back(from_cgal(p));
  return hull;
}

double polygon_area(const Polygon2& polygon) {
  if (polygon.size() < 3) return 0.0;
  const std::vector<P2> pts = to_cgal(polygon);
  return std::abs(CGAL::to_double(CGAL::polygon_area_2(pts.begin(), pts.end(), K())));
}

double polygon_distance(const Polygon2& a, const Polygon2& b) {
  if (a.empty() || b.empty()) return std::numeric_limits<double>::infinity();
  const std::vector<P2> ca = to_cgal(a), cb = to_cgal(b);
  if (inside_or_on(ca, cb.front()) || inside_or_on(cb, ca.front())) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = 0; j < b.size(); ++j) {
      best = std::min(best,
                      segment_distance(a[i], a[(i + 1) % a.size()], b[j], b[(j + 1) % b.size()]));
    }
  }
  return best;
}

std::vector<DeskCluster> desk_clusters(const std::vector<Polygon2>& desks,
                                       const DeskClusterOptions& options) {
  if (options.max_desks < 1) throw Error("desk clusters: max_desks must be >= 1");
  const std::size_t n = desks.size();
  std::vector<std::vector<bool>> near(n, std::vector<bool>(n, false));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      near[i][j] = near[j][i] = polygon_distance(desks[i], desks[j]) <= options.max_gap_m;
    }
  }
  // Grow connected sets one nearby desk at a time; sets kept sorted and unique.
  std::set<std::vector<std::size_t>> level, all;
  for (std::size_t i = 0; i < n; ++i) level.insert({i});
  all = level;
  for (int size = 2; size <= options.max_desks; ++size) {
    std::set<std::vector<std::size_t>> next;
    for (const auto& s : level) {
      for (std::size_t j = 0; j < n; ++j) {
        if (std::find(s.begin(), s.end(), j) != s.end()) continue;
        if (std::none_of(s.begin(), s.end(), [&](std::size_t i) { return near[i][j]; })) continue;
        std::vector<std::size_t> t = s;
        t.push_back(j);
        std::sort(t.begin(), t.end());
        next.insert(t);
      }
    }
    all.insert(next.begin(), next.end());
    level = std::move(next);
  }
  std::vector<DeskCluster> out;
  for (const auto& s : all) {
    DeskCluster c;
    c.desks = s;
    std::vector<Eigen::Vector2d> pts;
    for (std::size_t i : s) pts.insert(pts.end(), desks[i].begin(), desks[i].end());
    c.hull = convex_hull(pts);
    c.area_m2 = polygon_area(c.hull);
    out.push_back(std::move(c));
  }
  std::stable_sort(out.begin(), out.end(), [](const DeskCluster& a, const DeskCluster& b) {
    return a.desks.size() != b.desks.size() ? a.desks.size() < b.desks.size() : a.desks < b.desks;
  });
  return out;
}

std::optional<AngularInterval> subtended_interval(const Eigen::Vector2d& from,
                                                  const Polygon2& convex_polygon) {
  if (convex_polygon.empty()) return std::nullopt;
  const std::vector<P2> poly = to_cgal(convex_polygon);
  if (poly.size() >= 3 && inside_or_on(poly, to_cgal(from))) return std::nullopt;
  std::vector<double> angles;
  for (const auto& v : convex_polygon) {
    if ((v - from).norm() < 1e-12) return std::nullopt;  // standing on a vertex
    angles.push_back(bearing(from, v));
  }
  // Seen from outside a convex polygon its vertices span less than pi, so the smallest
  // covering interval is the one the polygon subtends.
  return smallest_covering_interval(angles);
}

bool pointing_hits(const Eigen::Vector2d& person, double pointing_yaw_rad,
                   const Polygon2& convex_polygon) {
  if (convex_polygon.empty()) return false;
  const std::optional<AngularInterval> iv = subtended_interval(person, convex_polygon);
  if (!iv) return true;
  return iv->contains(pointing_yaw_rad, 1e-12);
}

std::optional<RayHit> first_desk_hit(const Eigen::Vector2d& origin, double yaw_rad,
                                     const std::vector<Polygon2>& desks, double max_range_m) {
  const P2 o = to_cgal(origin);
  const K::Ray_2 ray(o, K::Direction_2(std::cos(yaw_rad), std::sin(yaw_rad)));
  std::optional<RayHit> best;
  auto consider = [&](std::size_t desk, const Eigen::Vector2d& p) {
    const double d = (p - origin).norm();
    if (d > max_range_m) return;
    if (!best || d < best->distance_m) best = RayHit{desk, d, p};
  };
  for (std::size_t k = 0; k < desks.size(); ++k) {
    const Polygon2& poly = desks[k];
    if (poly.size() >= 3 && inside_or_on(to_cgal(poly), o)) {
      consider(k, origin);
      continue;
    }
    // A corner the ray passes within kGrazeM of counts (the direction's cos/sin are rounded).
    constexpr double kGrazeM = 1e-9;
    const Eigen::Vector2d dir(std::cos(yaw_rad), std::sin(yaw_rad));
    for (const Eigen::Vector2d& v : poly) {
      const Eigen::Vector2d rel = v - origin;
      const double along = rel.dot(dir);
      if (along >= 0.0 && std::abs(dir.x() * rel.y() - dir.y() * rel.x()) <= kGrazeM) {
        consider(k, v);
      }
    }
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const K::Segment_2 seg(to_cgal(poly[i]), to_cgal(poly[(i + 1) % poly.size()]));
      if (!CGAL::do_intersect(ray, seg)) continue;  // exact predicate: corners count
      const auto x = CGAL::intersection(ray, seg);
      if (!x) {
        // Constructions are inexact; the predicate said they meet: use the nearer endpoint.
        consider(k, (poly[i] - origin).norm() < (poly[(i + 1) % poly.size()] - origin).norm()
                        ? poly[i]
                        : poly[(i + 1) % poly.size()]);
        continue;
      }
      if (const P2* p = boost::get<P2>(&*x)) {
        consider(k, from_cgal(*p));
      } else if (const K::Segment_2* s = boost::get<K::Segment_2>(&*x)) {
        const Eigen::Vector2d a = from_cgal(s->source()), b = from_cgal(s->target());
        consider(k, (a - origin).norm() < (b - origin).norm() ? a : b);
      }
    }
  }
  return best;
}

}  // namespace coseek::geometry
