// Angles, pointing matches (thesis 4.4.1), desk clusters (4.4.2), rays against desks, line of
// sight and the robot footprint.

#include "coseek/geometry/pointing.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "coseek/geometry/angles.hpp"
#include "coseek/geometry/footprint.hpp"
#include "coseek/geometry/grid_ray.hpp"

namespace coseek::geometry {
namespace {

Polygon2 rect(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

TEST(Angles, IntervalAcrossTheSeam) {
  // From 170 deg counter-clockwise to -170 deg: 20 degrees wide, across +-pi.
  const AngularInterval iv = AngularInterval::from_bounds(deg_to_rad(170), deg_to_rad(-170));
  EXPECT_NEAR(iv.width_rad, deg_to_rad(20), 1e-12);
  EXPECT_TRUE(iv.contains(kPi));
  EXPECT_TRUE(iv.contains(-kPi));
  EXPECT_TRUE(iv.contains(deg_to_rad(175)));
  EXPECT_TRUE(iv.contains(deg_to_rad(-175)));
  EXPECT_TRUE(iv.contains(deg_to_rad(170)));  // bounds included
  EXPECT_TRUE(iv.contains(deg_to_rad(-170)));
  EXPECT_FALSE(iv.contains(0.0));
  EXPECT_FALSE(iv.contains(deg_to_rad(160)));
  EXPECT_FALSE(iv.contains(deg_to_rad(-160)));
  EXPECT_NEAR(std::abs(iv.center_rad()), kPi, 1e-12);
  // The reverse interval is the other 340 degrees.
  const AngularInterval rev = AngularInterval::from_bounds(deg_to_rad(-170), deg_to_rad(170));
  EXPECT_NEAR(rev.width_rad, deg_to_rad(340), 1e-12);
  EXPECT_TRUE(rev.contains(0.0));
  EXPECT_FALSE(rev.contains(kPi));
}

TEST(Angles, SmallestCoveringInterval) {
  const AngularInterval iv =
      smallest_covering_interval({deg_to_rad(175), deg_to_rad(-178), deg_to_rad(-160)});
  EXPECT_NEAR(iv.start_rad, deg_to_rad(175), 1e-12);
  EXPECT_NEAR(iv.width_rad, deg_to_rad(25), 1e-12);
  EXPECT_NEAR(angle_difference(deg_to_rad(-179), deg_to_rad(179)), deg_to_rad(2), 1e-12);
}

TEST(Pointing, TwentyDegreeMarginAtItsEdge) {
  const Eigen::Vector2d person(0, 0);
  const std::vector<Viewpoint> vps{{{5.0, 0.0}, ViewpointKind::kDesk, 1}};
  EXPECT_TRUE(match_pointing(person, deg_to_rad(19.999), vps).has_value());
  EXPECT_TRUE(match_pointing(person, deg_to_rad(-20.0), vps).has_value());  // edge included
  EXPECT_FALSE(match_pointing(person, deg_to_rad(20.001), vps).has_value());
  EXPECT_FALSE(match_pointing(person, deg_to_rad(-20.01), vps).has_value());
  // Across the seam: viewpoint behind, pointing at 170 deg, bearing 180.
  const std::vector<Viewpoint> behind{{{-5.0, 0.0}, ViewpointKind::kDesk, 2}};
  const auto m = match_pointing(person, deg_to_rad(-170), behind);
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->deviation_rad, deg_to_rad(10), 1e-9);
}

TEST(Pointing, DeskViewpointsTakePrecedenceOverFrontiers) {
  const Eigen::Vector2d person(1, 1);
  std::vector<Viewpoint> vps{{{1.0, 6.0}, ViewpointKind::kFrontier, 7},  // straight up
                             {{6.0, 1.0}, ViewpointKind::kDesk, 3}};     // to the right
  // Pointing up matches the frontier only, but desk viewpoints exist: no match.
  EXPECT_FALSE(match_pointing(person, kPi / 2, vps).has_value());
  const auto desk = match_pointing(person, 0.1, vps);
  ASSERT_TRUE(desk.has_value());
  EXPECT_EQ(desk->viewpoint, 1u);
  // Without desk viewpoints the frontier one counts.
  vps.pop_back();
  const auto fr = match_pointing(person, kPi / 2, vps);
  ASSERT_TRUE(fr.has_value());
  EXPECT_EQ(fr->viewpoint, 0u);
  // The closest in angle wins.
  const std::vector<Viewpoint> two{{{5, 1}, ViewpointKind::kDesk, 0},
                                   {{5, 2.2}, ViewpointKind::kDesk, 1}};
  EXPECT_EQ(match_pointing({0, 0}, deg_to_rad(22), two)->viewpoint, 1u);
}

TEST(Clusters, OneTwoAndThreeDesks) {
  // Three desks in a row 1 m apart and one far away.
  const std::vector<Polygon2> desks{rect(0, 0, 1, 1), rect(2, 0, 3, 1), rect(4, 0, 5, 1),
                                    rect(20, 20, 21, 21)};
  DeskClusterOptions o;
  o.max_gap_m = 1.0;
  const std::vector<DeskCluster> cl = desk_clusters(desks, o);
  // Singles (4), pairs {0,1}, {1,2} ({0,2} is 3 m apart and not connected), the triple.
  ASSERT_EQ(cl.size(), 7u);
  EXPECT_EQ(cl[4].desks, (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(cl[5].desks, (std::vector<std::size_t>{1, 2}));
  EXPECT_EQ(cl[6].desks, (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_NEAR(cl[0].area_m2, 1.0, 1e-12);
  EXPECT_NEAR(cl[4].area_m2, 3.0, 1e-12);  // hull of the outer vertices: 3 x 1
  EXPECT_NEAR(cl[6].area_m2, 5.0, 1e-12);
  EXPECT_EQ(cl[6].hull.size(), 4u);
  // At most three desks per cluster even when four are close.
  const std::vector<Polygon2> four{rect(0, 0, 1, 1), rect(1.5, 0, 2.5, 1), rect(3, 0, 4, 1),
                                   rect(4.5, 0, 5.5, 1)};
  for (const auto& c : desk_clusters(four, o)) EXPECT_LE(c.desks.size(), 3u);
  // An L-shaped triple: the hull area exceeds the desks' sum.
  const std::vector<Polygon2> ell{rect(0, 0, 1, 1), rect(1.5, 0, 2.5, 1), rect(0, 1.5, 1, 2.5)};
  const auto lc = desk_clusters(ell, o);
  EXPECT_NEAR(lc.back().area_m2, 2.5 * 2.5 - 0.5 * 1.5 * 1.5, 1e-12);
}

TEST(Clusters, PointingHitsWithinTheSubtendedInterval) {
  // Two desks side by side ahead of the person; pointing between them hits the cluster.
  const std::vector<Polygon2> desks{rect(4, -2, 5, -1), rect(4, 1, 5, 2)};
  DeskClusterOptions o;
  o.max_gap_m = 2.5;
  const auto cl = desk_clusters(desks, o);
  ASSERT_EQ(cl.size(), 3u);
  const Eigen::Vector2d person(0, 0);
  EXPECT_TRUE(pointing_hits(person, 0.0, cl[2].hull));   // the gap between the desks
  EXPECT_FALSE(pointing_hits(person, 0.0, cl[0].hull));  // misses each single desk
  EXPECT_FALSE(pointing_hits(person, 0.0, cl[1].hull));
  const double edge = std::atan2(2.0, 4.0);  // the upper-left vertex (4, 2)
  EXPECT_TRUE(pointing_hits(person, edge - 1e-9, cl[2].hull));
  EXPECT_FALSE(pointing_hits(person, edge + 1e-6, cl[2].hull));
  // Behind the person across the seam.
  const Polygon2 back = convex_hull({{-5, -1}, {-4, -1}, {-4, 1}, {-5, 1}});
  EXPECT_TRUE(pointing_hits(person, kPi, back));
  EXPECT_TRUE(pointing_hits(person, -kPi + 0.1, back));
  EXPECT_FALSE(pointing_hits(person, kPi / 2, back));
  // Inside the hull every direction hits.
  EXPECT_TRUE(pointing_hits({4.5, 0}, 1.0, cl[2].hull));
}

TEST(Rays, FirstDeskAndCornerGrazing) {
  const std::vector<Polygon2> desks{rect(4, -1, 5, 1), rect(2, -0.5, 3, 0.5), rect(0, 3, 1, 4)};
  const auto hit = first_desk_hit({0, 0}, 0.0, desks);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->desk, 1u);  // the nearer desk shadows the farther one
  EXPECT_NEAR(hit->distance_m, 2.0, 1e-12);
  // A ray through exactly the corner (1, 3) of desk 2 grazes it: counts as a hit.
  const auto graze = first_desk_hit({0, 2}, kPi / 4, desks);
  ASSERT_TRUE(graze.has_value());
  EXPECT_EQ(graze->desk, 2u);
  EXPECT_NEAR(graze->distance_m, std::sqrt(2.0), 1e-9);
  // Just past the corner it misses.
  EXPECT_FALSE(first_desk_hit({0, 2}, kPi / 4 - 1e-6, {desks[2]}).has_value());
  // Along an edge (collinear): the nearest point of the edge.
  const auto along = first_desk_hit({-1, 3}, 0.0, {desks[2]});
  ASSERT_TRUE(along.has_value());
  EXPECT_NEAR(along->distance_m, 1.0, 1e-12);
  // Range limit and pointing away.
  EXPECT_FALSE(first_desk_hit({0, 0}, 0.0, desks, 1.5).has_value());
  EXPECT_FALSE(first_desk_hit({0, 0}, kPi, desks).has_value());
}

TEST(LineOfSight, OccupancyGridAndCorners) {
  Grid2 g;
  g.resolution = 1.0;
  g.width = 5;
  g.height = 5;
  std::vector<Occupancy> occ(g.size(), Occupancy::kFree);
  occ[g.index({2, 2})] = Occupancy::kOccupied;
  EXPECT_FALSE(line_of_sight(g, occ, {0.5, 2.5}, {4.5, 2.5}));
  EXPECT_TRUE(line_of_sight(g, occ, {0.5, 0.5}, {4.5, 0.5}));
  // Exactly through the corner (2, 2) of the blocked cell: the supercover touches it.
  EXPECT_FALSE(line_of_sight(g, occ, {0.5, 0.5}, {3.5, 3.5}));
  const auto cells = cells_on_segment(g, {0.5, 0.5}, {2.5, 2.5});
  EXPECT_EQ(cells.size(), 7u);  // three diagonal steps through corners, two side cells each
  occ[g.index({1, 4})] = Occupancy::kUnknown;
  EXPECT_FALSE(line_of_sight(g, occ, {0.5, 4.5}, {4.5, 4.5}));
  LineOfSightOptions o;
  o.unknown_blocks = false;
  EXPECT_TRUE(line_of_sight(g, occ, {0.5, 4.5}, {4.5, 4.5}, o));
  EXPECT_FALSE(line_of_sight(g, occ, {0.5, 4.5}, {6.5, 4.5}));  // leaves the grid
}

TEST(Footprint, CylinderAgainstBoxes) {
  // A wall along x = 2 (0.1 m thick), a desk 0.75 m high, rotated 45 degrees at (0, 3).
  const std::vector<OrientedBox> boxes{
      {{2.0, 0.0, 1.0}, {0.1, 10.0, 2.0}, 0.0},
      {{0.0, 3.0, 0.375}, {1.0, 1.0, 0.75}, kPi / 4},
  };
  const FootprintChecker fc(boxes);
  EXPECT_FALSE(fc.collides({0.0, 0.0}));
  EXPECT_FALSE(fc.collides({1.69, 0.0}));  // 0.26 m from the wall face at 1.95
  EXPECT_TRUE(fc.collides({1.71, 0.0}));
  EXPECT_NEAR(fc.clearance_m({1.0, 0.0}), 1.95 - 1.0 - 0.25, 1e-6);
  // The rotated desk reaches sqrt(0.5) = 0.707 m along its diagonal (the +y corner).
  EXPECT_TRUE(fc.collides({0.0, 3.0 - 0.707 - 0.24}));
  EXPECT_FALSE(fc.collides({0.0, 3.0 - 0.707 - 0.26}));
  EXPECT_NEAR(fc.clearance_m({1.5, 0.0}), 0.2, 1e-6);
  EXPECT_TRUE(FootprintChecker({}).clearance_m({0, 0}) > 1e9);
}

TEST(PointInPolygon, ConcaveLShapeAgainstItsTwoRectangles) {
  // An L of the rectangles [0,2]x[0,1] and [0,1]x[1,2], clockwise; a point is inside the L
  // exactly when it is inside one of the rectangles (points kept off the edges).
  const Polygon2 l = {{0, 0}, {0, 2}, {1, 2}, {1, 1}, {2, 1}, {2, 0}};
  for (double x = -0.45; x < 2.5; x += 0.1) {
    for (double y = -0.45; y < 2.5; y += 0.1) {
      const bool in_rects =
          (x > 0 && x < 2 && y > 0 && y < 1) || (x > 0 && x < 1 && y > 0 && y < 2);
      EXPECT_EQ(point_in_polygon(l, {x, y}), in_rects) << x << " " << y;
    }
  }
  const std::array<Eigen::Vector2d, 4> square = {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0),
                                                 Eigen::Vector2d(1, 1), Eigen::Vector2d(0, 1)};
  EXPECT_TRUE(point_in_polygon(square, {0.5, 0.5}));
  EXPECT_FALSE(point_in_polygon(square, {1.5, 0.5}));
}

TEST(PointPolygonDistance, ZeroInsideAndEuclideanOutside) {
  const Polygon2 square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_DOUBLE_EQ(point_polygon_distance(square, {0.3, 0.6}), 0.0);
  EXPECT_NEAR(point_polygon_distance(square, {1.5, 0.5}), 0.5, 1e-12);    // to an edge
  EXPECT_NEAR(point_polygon_distance(square, {-0.3, -0.4}), 0.5, 1e-12);  // to a corner
  EXPECT_NEAR(point_polygon_distance(square, {0.5, 3.0}), 2.0, 1e-12);
  EXPECT_TRUE(std::isinf(point_polygon_distance(Polygon2{{0, 0}, {1, 0}}, {0, 0})));
}

}  // namespace
}  // namespace coseek::geometry
