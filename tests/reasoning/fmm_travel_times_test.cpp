// FMM-backed travel-time oracle against the straight-line oracle and analytic detours.

#include "coseek/reasoning/fmm_travel_times.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace coseek::reasoning {
namespace {

using geometry::Cell;
using geometry::Grid2;
using geometry::Occupancy;

// A 10 m x 10 m room at 0.1 m, all free.
struct Room {
  Grid2 grid = Grid2::covering({0.0, 0.0}, {10.0, 10.0}, 0.1);
  std::vector<Occupancy> occ = std::vector<Occupancy>(grid.size(), Occupancy::kFree);
  void block(double x0, double y0, double x1, double y1, Occupancy o = Occupancy::kOccupied) {
    for (int y = 0; y < grid.height; ++y) {
      for (int x = 0; x < grid.width; ++x) {
        const Eigen::Vector2d c = grid.center_of({x, y});
        if (c.x() >= x0 && c.x() <= x1 && c.y() >= y0 && c.y() <= y1) occ[grid.index({x, y})] = o;
      }
    }
  }
};

// In the open, FMM never undercuts the straight line (by more than the bilinear query's half
// cell) and exceeds it by at most the geometry module's documented first-order bound
// h (0.35 ln(1 + r/h) + 0.35) (docs/fmm.md) plus one cell (a point source off its cell's centre
// starts at its distance to the centre; the query is bilinear); along an axis within a cell.
TEST(FmmTravelTimes, EmptyRoomMatchesStraightLine) {
  Room room;
  for (int order : {1, 2}) {
    FmmTravelTimeOptions o;
    o.walking_speed_mps = 0.8;
    o.fmm_order = order;
    FmmTravelTimes fmm(room.grid, room.occ, o);
    StraightLineTravelTimes line(0.8);
    const double h = room.grid.resolution / o.walking_speed_mps;
    const std::vector<Eigen::Vector2d> pts = {
        {1.03, 1.07}, {8.5, 2.2}, {4.4, 9.1}, {9.2, 8.8}, {5.0, 5.0}};
    for (std::size_t i = 0; i < pts.size(); ++i) {
      for (std::size_t j = 0; j < pts.size(); ++j) {
        if (i == j) continue;
        const Place a = Place::point(static_cast<int>(i), pts[i]);
        const Place b = Place::point(static_cast<int>(j), pts[j]);
        const double t = fmm.time_s(a, b);
        const double ref = line.time_s(a, b);
        EXPECT_GT(t, ref - 0.5 * h) << order << ": " << i << " -> " << j;
        EXPECT_LT(t, ref + h * (0.35 * std::log(1.0 + ref / h) + 0.35) + h)
            << order << ": " << i << " -> " << j;
      }
    }
    // Along an axis: within a cell.
    EXPECT_NEAR(fmm.time_s(Place::point(10, {1.05, 5.05}), Place::point(11, {8.95, 5.05})),
                7.9 / 0.8, h);
  }
}

TEST(FmmTravelTimes, WallForcesDetour) {
  Room room;
  room.block(4.95, 0.0, 5.05, 8.0);  // a wall at x = 5 from the floor up to y = 8
  FmmTravelTimes fmm(room.grid, room.occ);
  const Place a = Place::point(0, {2.0, 2.0});
  const Place b = Place::point(1, {8.0, 2.0});
  // Around the wall's end (5, 8.1): two legs of sqrt(3^2 + 6.1^2).
  const double detour = 2.0 * std::hypot(3.0, 6.1);
  const double t = fmm.time_s(a, b);
  EXPECT_GT(t, detour - 0.2);
  EXPECT_LT(t, detour + 0.5);
  EXPECT_GT(t, 6.0 + 6.0);  // far longer than the 6 s straight line
  const auto path = fmm.path(a, b);
  ASSERT_TRUE(path.has_value());
  double top_y = 0.0;
  for (const auto& p : *path) top_y = std::max(top_y, p.y());
  EXPECT_GT(top_y, 8.0);  // the path goes round the wall's end
}

TEST(FmmTravelTimes, SealedAreaIsUnreachable) {
  Room room;
  room.block(4.95, 0.0, 5.05, 10.0);
  FmmTravelTimes fmm(room.grid, room.occ);
  EXPECT_EQ(fmm.time_s(Place::point(0, {2.0, 2.0}), Place::point(1, {8.0, 2.0})), kUnreachable);
}

// reset() on a changed map gives the times of a new oracle on that map, bit for bit, and
// forgets the desks and frontiers registered before (an unregistered desk is its centre point).
TEST(FmmTravelTimes, ResetEqualsANewOracle) {
  Room before;
  before.block(0.0, 6.0, 10.0, 10.0, Occupancy::kUnknown);
  before.block(3.0, 2.0, 3.3, 5.0);
  Room after = before;
  after.block(0.0, 6.0, 6.0, 8.0, Occupancy::kFree);  // explored: a shortcut opens
  after.block(6.5, 1.0, 6.8, 4.0);                    // a new wall
  after.block(3.0, 2.0, 3.3, 3.0, Occupancy::kFree);  // part of the old one was the person
  after.block(6.6, 6.0, 6.7, 10.0);                   // a wall seen in the unknown
  const std::vector<Eigen::Vector2d> desk = {{4.0, 4.0}, {5.0, 4.0}, {5.0, 5.0}, {4.0, 5.0}};
  const std::vector<Eigen::Vector2d> desk2 = {{7.5, 2.0}, {8.5, 2.0}, {8.5, 3.0}, {7.5, 3.0}};
  const std::vector<Cell> frontier = {{20, 59}, {21, 59}, {22, 59}};
  const std::vector<Cell> frontier2 = {{62, 59}, {63, 59}};
  const std::vector<Cell> frontier3 = {{70, 59}, {71, 59}};
  FmmTravelTimes reused(before.grid, before.occ);
  reused.set_desk(1, outline_cells(before.grid, desk));
  reused.set_desk(2, outline_cells(before.grid, desk2));
  reused.set_frontier(7, frontier);
  reused.set_frontier(8, frontier2);
  const DeskInfo d1{1, {4.5, 4.5}, false}, d2{2, {8.0, 2.5}, false};
  const FrontierInfo f7{7, {2.15, 5.95}, 0.3, true}, f8{8, {6.25, 5.95}, 0.2, true};
  const FrontierInfo f9{9, {7.05, 5.95}, 0.2, true};
  const Place p = Place::point(0, {1.0, 1.0});
  const double t_before = reused.time_s(p, Place::desk(d2));
  reused.set_frontier(9, frontier3);
  const double stay_before = reused.min_stay_s(Place::frontier(f8), Place::frontier(f9));
  reused.reset(after.occ);
  FmmTravelTimes fresh(after.grid, after.occ);
  for (FmmTravelTimes* f : {&reused, &fresh}) {
    f->set_desk(2, outline_cells(after.grid, desk2));  // desk 1 and frontier 7 are gone
    f->set_frontier(8, frontier2);
    f->set_frontier(9, frontier3);
  }
  EXPECT_NE(reused.time_s(p, Place::desk(d2)), t_before);  // the new wall is in the way
  EXPECT_NE(reused.min_stay_s(Place::frontier(f8), Place::frontier(f9)), stay_before);
  const std::vector<Place> places = {p,
                                     Place::desk(d1),
                                     Place::desk(d2),
                                     Place::frontier(f7),
                                     Place::frontier(f8),
                                     Place::frontier(f9),
                                     Place::point(3, {8.0, 7.0})};
  for (const Place& a : places) {
    for (const Place& b : places) {
      EXPECT_EQ(reused.time_s(a, b), fresh.time_s(a, b));
      EXPECT_EQ(reused.min_stay_s(a, b), fresh.min_stay_s(a, b));
    }
  }
}

TEST(FmmTravelTimes, DeskOutlineIsTheSource) {
  Room room;
  const std::vector<Eigen::Vector2d> desk = {{4.0, 4.0}, {6.0, 4.0}, {6.0, 5.0}, {4.0, 5.0}};
  room.block(4.0, 4.0, 6.0, 5.0);
  FmmTravelTimes fmm(room.grid, room.occ);
  fmm.set_desk(3, outline_cells(room.grid, desk));
  const DeskInfo d{3, {5.0, 4.5}, false};
  // 2 m below the desk's lower edge, and 3 m left of its left edge.
  EXPECT_NEAR(fmm.time_s(Place::point(0, {5.0, 2.0}), Place::desk(d)), 2.0, 0.15);
  EXPECT_NEAR(fmm.time_s(Place::desk(d), Place::point(1, {1.0, 4.5})), 3.0, 0.15);
  // Desk to desk: outline to outline.
  const std::vector<Eigen::Vector2d> desk2 = {{4.0, 7.0}, {6.0, 7.0}, {6.0, 8.0}, {4.0, 8.0}};
  room.block(4.0, 7.0, 6.0, 8.0);
  FmmTravelTimes fmm2(room.grid, room.occ);
  fmm2.set_desk(3, outline_cells(room.grid, desk));
  fmm2.set_desk(4, outline_cells(room.grid, desk2));
  const DeskInfo d2{4, {5.0, 7.5}, false};
  EXPECT_NEAR(fmm2.time_s(Place::desk(d), Place::desk(d2)), 2.0, 0.2);
  EXPECT_NEAR(fmm2.time_s(Place::desk(d2), Place::desk(d)),
              fmm2.time_s(Place::desk(d), Place::desk(d2)), 0.2);
}

TEST(FmmTravelTimes, MinimumStayThroughUnknown) {
  Room room;
  room.block(5.0, 0.0, 10.0, 10.0, Occupancy::kUnknown);  // the right half is unknown
  // A wall inside the unknown between the two frontiers forces the stay time up.
  room.block(5.0, 4.95, 8.0, 5.05, Occupancy::kOccupied);
  FmmTravelTimes fmm(room.grid, room.occ);
  std::vector<Cell> f1, f2;
  for (int y = 10; y < 20; ++y) f1.push_back({49, y});  // x = 4.95, y = 1.0 .. 2.0
  for (int y = 80; y < 90; ++y) f2.push_back({49, y});  // y = 8.0 .. 9.0
  fmm.set_frontier(1, f1);
  fmm.set_frontier(2, f2);
  const Place p1 = Place::frontier({1, {4.95, 1.5}, 1.0, true});
  const Place p2 = Place::frontier({2, {4.95, 8.5}, 1.0, true});
  EXPECT_DOUBLE_EQ(fmm.min_stay_s(p1, p1), 5.0);  // thesis 3.3.1
  // Known space: straight up the free left half, 6 m between the frontiers' nearest cells.
  EXPECT_NEAR(fmm.time_s(p1, p2), 6.0, 0.15);
  // Unknown space: round the wall's end at (8.05, 5): from (5, 2) to (8.1, 5) to (5, 8).
  const double detour = 2.0 * std::hypot(3.1, 3.0);
  const double stay = fmm.min_stay_s(p1, p2);
  EXPECT_GT(stay, detour - 0.2);
  EXPECT_LT(stay, detour + 0.5);
  EXPECT_NEAR(fmm.min_stay_s(p2, p1), stay, 0.2);
}

// The bounded minimum stay: the exact one where it is within the limit; beyond, a finite value
// above the limit when the frontiers are connected through the unknown, kUnreachable when not.
TEST(FmmTravelTimes, BoundedMinimumStayAnswersComparisonsAsTheExactOne) {
  Room room;
  room.block(5.0, 0.0, 10.0, 10.0, Occupancy::kUnknown);
  room.block(5.0, 4.95, 8.0, 5.05, Occupancy::kOccupied);   // a wall inside the unknown
  room.block(5.0, 6.45, 10.0, 6.55, Occupancy::kOccupied);  // seals frontier 3 off
  FmmTravelTimes fmm(room.grid, room.occ);
  std::vector<Cell> f1, f2, f3;
  for (int y = 10; y < 20; ++y) f1.push_back({49, y});  // below the first wall
  for (int y = 52; y < 62; ++y) f2.push_back({49, y});  // between the walls
  for (int y = 80; y < 90; ++y) f3.push_back({49, y});  // above the second wall
  fmm.set_frontier(1, f1);
  fmm.set_frontier(2, f2);
  fmm.set_frontier(3, f3);
  const std::vector<Place> fs{Place::frontier({1, {4.95, 1.5}, 1.0, true}),
                              Place::frontier({2, {4.95, 5.7}, 1.0, true}),
                              Place::frontier({3, {4.95, 8.5}, 1.0, true})};
  int exact = 0, beyond = 0, unreachable = 0;
  for (const double limit : {0.5, 2.0, 4.0, 7.0, 12.0, 100.0}) {
    for (const Place& a : fs) {
      for (const Place& b : fs) {
        const double want = fmm.min_stay_s(a, b);
        const double got = fmm.min_stay_within_s(a, b, limit);
        if (want <= limit) {
          EXPECT_EQ(got, want) << a.id << " " << b.id << " limit " << limit;
          ++exact;
        } else if (std::isfinite(want)) {
          EXPECT_GT(got, limit) << a.id << " " << b.id << " limit " << limit;
          EXPECT_TRUE(std::isfinite(got));
          ++beyond;
        } else {
          EXPECT_FALSE(std::isfinite(got));
          ++unreachable;
        }
      }
    }
  }
  EXPECT_GT(exact, 6);
  EXPECT_GT(beyond, 3);
  EXPECT_GT(unreachable, 3);
}

TEST(FmmTravelTimes, MapChangesAreApplied) {
  Room room;
  FmmTravelTimes fmm(room.grid, room.occ);
  const Place a = Place::point(0, {2.0, 2.0});
  const Place b = Place::point(1, {8.0, 2.0});
  EXPECT_NEAR(fmm.time_s(a, b), 6.0, 0.15);
  std::vector<geometry::SpeedMap::Change> wall;
  for (int y = 0; y < 80; ++y) wall.push_back({{50, y}, Occupancy::kOccupied});
  fmm.apply(wall);
  EXPECT_GT(fmm.time_s(a, b), 12.0);
}

}  // namespace
}  // namespace coseek::reasoning
