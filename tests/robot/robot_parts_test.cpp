// The robot's parts with invariants of their own (robot/src): the person tracker's stays at desks,
// the path follower and the re-estimation of a stored route whose frontier vanished, each against
// a hand-worked or analytic answer or the reasoning function it must call with the right inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "coseek/geometry/travel_time_field.hpp"
#include "coseek/reasoning/route_estimation.hpp"
#include "path_follower.hpp"
#include "person_tracker.hpp"
#include "robot_agent_impl.hpp"

namespace coseek::robot {
namespace {

perception::Desk desk(int id, double x0, double y0, double x1, double y1) {
  perception::Desk d;
  d.id = id;
  d.polygon = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  return d;
}

// A desk from (0, 0) to (1, 1); the rule: within 0.5 m, gaps of at most 1 s, at least 2 s.
const StayRule kRule{0.5, 1.0, 2.0};

TEST(PersonTracker, AddKeepsTheLastSightingAndReturnsTheOneBefore) {
  PersonTracker t;
  EXPECT_FALSE(t.add(1.0, {2, 0}, false).has_value());
  const auto before = t.add(1.5, {3, 0}, false);
  ASSERT_TRUE(before.has_value());
  EXPECT_EQ(before->time_s, 1.0);
  ASSERT_NE(t.last(), nullptr);
  EXPECT_EQ(t.last()->position_m, Eigen::Vector2d(3, 0));
  EXPECT_TRUE(t.seen_within(2.0, 0.5));
  EXPECT_FALSE(t.seen_within(2.01, 0.5));
}

TEST(PersonTracker, AStayIsARunOfNearSightingsLongEnoughWithoutLongGaps) {
  PersonTracker t;
  const std::vector<perception::Desk> desks{desk(7, 0, 0, 1, 1)};
  // 1.2 m from the edge (too far), then 0.3 m from it from t = 1 to t = 2.5 (1.5 s: too short).
  t.add(0.0, {2.2, 0.5}, false);
  for (double s = 1.0; s <= 2.5 + 1e-9; s += 0.5) t.add(s, {1.3, 0.5}, false);
  EXPECT_TRUE(t.find_stays(desks, kRule).empty());
  // A gap of 1.5 s restarts the run at t = 4; it lasts to t = 6: a stay of 2 s.
  for (double s = 4.0; s <= 6.0 + 1e-9; s += 0.5) t.add(s, {1.3, 0.5}, false);
  const std::vector<PersonStay> stays = t.find_stays(desks, kRule);
  ASSERT_EQ(stays.size(), 1u);
  EXPECT_EQ(stays[0].desk, 7);
  EXPECT_DOUBLE_EQ(stays[0].from_s, 4.0);
  EXPECT_DOUBLE_EQ(stays[0].to_s, 6.0);
  EXPECT_TRUE(t.seen_searching(7));
  // A desk seen searched is not reported again.
  for (double s = 6.5; s <= 9.0 + 1e-9; s += 0.5) t.add(s, {0.5, 0.5}, false);
  EXPECT_TRUE(t.find_stays(desks, kRule).empty());
}

TEST(PersonTracker, TalkingIsNoSearchAndAGrownOutlineIsCheckedFromTheStart) {
  PersonTracker t;
  // Standing 0.8 m from the first outline for 3 s, talking for the first 2 of them.
  for (double s = 0.0; s <= 3.0 + 1e-9; s += 0.5) t.add(s, {1.8, 0.5}, s < 2.0);
  EXPECT_TRUE(t.find_stays({desk(3, 0, 0, 1, 1)}, kRule).empty());
  // The outline grew to x = 1.6: the same sightings are 0.2 m from it, but talking until t = 2,
  // so the stay runs from 2 to 3 s only: too short. Not talking, it would have counted.
  EXPECT_TRUE(t.find_stays({desk(3, 0, 0, 1.6, 1)}, kRule).empty());
  PersonTracker quiet;
  for (double s = 0.0; s <= 3.0 + 1e-9; s += 0.5) quiet.add(s, {1.8, 0.5}, false);
  EXPECT_TRUE(quiet.find_stays({desk(3, 0, 0, 1, 1)}, kRule).empty());
  const std::vector<PersonStay> stays = quiet.find_stays({desk(3, 0, 0, 1.6, 1)}, kRule);
  ASSERT_EQ(stays.size(), 1u);
  EXPECT_DOUBLE_EQ(stays[0].from_s, 0.0);
  EXPECT_DOUBLE_EQ(stays[0].to_s, 2.0);
}

// A 4 m x 2 m room of 0.1 m cells, free but for a wall at x = 2 from y = 0 to 1.5.
struct Room {
  geometry::Grid2 grid = geometry::Grid2::covering({0, 0}, {4, 2}, 0.1);
  geometry::SpeedMap free = geometry::SpeedMap::all_free(grid);
  geometry::SpeedMap walled;
  Room() {
    std::vector<geometry::Occupancy> occ(grid.size(), geometry::Occupancy::kFree);
    for (std::size_t i = 0; i < grid.size(); ++i) {
      const Eigen::Vector2d p = grid.center_of(grid.cell_at(i));
      if (std::abs(p.x() - 2.05) < 0.06 && p.y() < 1.5) occ[i] = geometry::Occupancy::kOccupied;
    }
    walled = geometry::SpeedMap(grid, occ);
  }
};

TEST(PathFollower, DrivesTheStraightLineOfAnOpenRoomToItsGoal) {
  const Room room;
  PathFollower f;
  ASSERT_TRUE(f.plan(room.grid, room.free, {0.55, 1.05}, {3.45, 1.05}));
  EXPECT_TRUE(f.active());
  geometry::Pose2 pose{0.55, 1.05, 0.0};
  double odometer_m = 0.0;
  for (int k = 0; k < 100 && f.active(); ++k)
    EXPECT_FALSE(f.drive(pose, odometer_m, 0.3, 10.0, room.grid, room.free));
  EXPECT_TRUE(f.finished());
  // The goal within a waypoint's tolerance and a cell; the distance driven is the straight line.
  EXPECT_LT((pose.position() - Eigen::Vector2d(3.45, 1.05)).norm(), 0.1);
  EXPECT_NEAR(odometer_m, 2.9, 0.1);
}

TEST(PathFollower, GoesAroundAWallAndSeesItsPathBlockedWhenTheMapCloses) {
  const Room room;
  PathFollower f;
  const Eigen::Vector2d from(0.55, 0.55), goal(3.45, 0.55);
  ASSERT_TRUE(f.plan(room.grid, room.walled, from, goal));
  EXPECT_FALSE(f.blocked(room.grid, room.walled, from));
  // Around the wall's end at y = 1.5: longer than the straight 2.9 m.
  geometry::Pose2 pose{from.x(), from.y(), 0.0};
  double odometer_m = 0.0;
  for (int k = 0; k < 400 && f.active(); ++k) {
    const Eigen::Vector2d before = pose.position();
    ASSERT_FALSE(f.drive(pose, odometer_m, 0.1, 10.0, room.grid, room.walled));
    // Never through the wall: a step crossing its line does so above its end (a corner cell of
    // it may be grazed).
    const Eigen::Vector2d after = pose.position();
    if ((before.x() - 2.05) * (after.x() - 2.05) < 0.0) {
      const double s = (2.05 - before.x()) / (after.x() - before.x());
      EXPECT_GT(before.y() + s * (after.y() - before.y()), 1.4);
    }
  }
  EXPECT_TRUE(f.finished());
  EXPECT_GT(odometer_m, 2.0 * std::hypot(1.45, 0.95) - 0.2);
  // Planned on the open room, the straight path is blocked once the wall is in the map, and
  // driving into it stops at the wall and clears the path.
  ASSERT_TRUE(f.plan(room.grid, room.free, from, goal));
  EXPECT_TRUE(f.blocked(room.grid, room.walled, from));
  pose = {from.x(), from.y(), 0.0};
  bool stopped = false;
  for (int k = 0; k < 100 && f.active() && !stopped; ++k)
    stopped = f.drive(pose, odometer_m, 0.3, 10.0, room.grid, room.walled);
  EXPECT_TRUE(stopped);
  EXPECT_TRUE(f.empty());
  EXPECT_LT(pose.x, 2.0);
}

TEST(PathFollower, NoPathToAnEnclosedGoal) {
  const Room room;
  std::vector<geometry::Occupancy> occ(room.grid.size(), geometry::Occupancy::kFree);
  for (std::size_t i = 0; i < room.grid.size(); ++i) {
    const Eigen::Vector2d p = room.grid.center_of(room.grid.cell_at(i));
    if (std::abs(p.x() - 2.05) < 0.06) occ[i] = geometry::Occupancy::kOccupied;  // a whole wall
  }
  const geometry::SpeedMap closed(room.grid, occ);
  PathFollower f;
  EXPECT_FALSE(f.plan(room.grid, closed, {0.55, 0.55}, {3.45, 0.55}));
  EXPECT_TRUE(f.empty());
  EXPECT_FALSE(f.active());
}

// A stored route through the unknown: from a point at the origin, out at frontier 1 (5, 0) and
// back there, to the same point 30 s later; straight lines at 1 m/s (travel 10 s, stay 20 s).
// Desk 1 was known then; desks 3 and 4 were found since, behind frontier 1.
struct VanishedCase {
  reasoning::StraightLineTravelTimes travel{1.0};
  reasoning::FrontierInfo f1{1, {5.0, 0.0}, 1.0}, f2{2, {9.0, 0.0}, 1.0};
  std::vector<reasoning::DeskInfo> desks{
      {1, {1.0, 1.0}, false}, {3, {6.0, 2.0}, false}, {4, {7.0, -1.0}, false}};
  StoredEstimation stored;
  reasoning::RouteEstimationOptions options;

  VanishedCase() {
    stored.origin = reasoning::Place::point(0, {0.0, 0.0});
    stored.destination = reasoning::Place::point(1, {0.0, 0.0});
    const reasoning::Place f = reasoning::Place::frontier(f1);
    stored.candidate.steps = {reasoning::RouteStep::passage(f, f)};
    stored.candidate.travel_time_s = 10.0;
    stored.candidate.stay_time_s = 20.0;
    stored.candidate.min_stay_s = 5.0;
    stored.candidate.deviation_s = 20.0;
    stored.from_s = 10.0;
    stored.to_s = 40.0;
    stored.desks_then = {1};
  }
};

std::vector<std::string> stops_text(const reasoning::RouteCandidate& c) {
  std::vector<std::string> out;
  for (const auto& p : c.stops()) out.push_back(reasoning::to_string(p));
  return out;
}

TEST(ReestimateStored, NothingWhileTheRoutesFrontiersExist) {
  VanishedCase v;
  EXPECT_FALSE(reestimate_stored(v.stored, v.desks, {v.f1, v.f2}, v.travel, v.options));
  // A desk-only route has no frontier to vanish.
  StoredEstimation desk_only = v.stored;
  desk_only.candidate.steps = {reasoning::RouteStep::desk(reasoning::Place::desk(v.desks[0]))};
  EXPECT_FALSE(reestimate_stored(desk_only, v.desks, {v.f2}, v.travel, v.options));
}

TEST(ReestimateStored, IsReestimateAfterVanishedOverTheNewAreasDesksAndTheCurrentFrontiers) {
  VanishedCase v;
  const std::vector<reasoning::FrontierInfo> now{v.f2};  // frontier 1 vanished
  const auto r = reestimate_stored(v.stored, v.desks, now, v.travel, v.options);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->vanished_frontier, 1);
  // The new area's desks: those not known when the route was estimated.
  ASSERT_EQ(r->area_desks.size(), 2u);
  EXPECT_EQ(r->area_desks[0].id, 3);
  EXPECT_EQ(r->area_desks[1].id, 4);
  // thesis 3.3.1: the stay is the elapsed time, from the vanished frontier back to it.
  ASSERT_TRUE(r->problem.has_value());
  EXPECT_EQ(r->problem->problem.elapsed_s, 20.0);
  EXPECT_TRUE(r->problem->problem.origin.same_as(reasoning::Place::frontier(v.f1)));
  EXPECT_TRUE(r->problem->problem.destination.same_as(reasoning::Place::frontier(v.f1)));
  // The sub-estimation is reestimate_after_vanished's for those inputs, candidate by candidate.
  const std::vector<reasoning::DeskInfo> area{v.desks[1], v.desks[2]};
  const auto want =
      reasoning::reestimate_after_vanished(v.stored.candidate, 1, area, now, v.travel, v.options);
  ASSERT_TRUE(want.has_value());
  ASSERT_TRUE(r->sub.has_value());
  ASSERT_EQ(r->sub->candidates.size(), want->candidates.size());
  ASSERT_FALSE(want->candidates.empty());
  for (std::size_t k = 0; k < want->candidates.size(); ++k) {
    EXPECT_EQ(stops_text(r->sub->candidates[k]), stops_text(want->candidates[k])) << k;
    EXPECT_EQ(r->sub->candidates[k].travel_time_s, want->candidates[k].travel_time_s) << k;
  }
  // The best one by hand: frontier 1 -> desk 3 -> desk 4 -> frontier 1 (or the reverse), with
  // sqrt(5) + sqrt(10) + sqrt(5) m walked and two 5 s searches: 17.63 s against the 20 s stay.
  const double best = 2.0 * std::sqrt(5.0) + std::sqrt(10.0) + 10.0;
  EXPECT_NEAR(want->candidates[0].travel_time_s, best, 1e-9);
  // Spliced back: the stored route with the passage replaced, travel added, against 30 s.
  const auto spliced =
      reasoning::splice_reestimation(v.stored.candidate, *r->problem, *want, v.travel);
  ASSERT_EQ(r->spliced.size(), spliced.size());
  for (std::size_t k = 0; k < spliced.size(); ++k) {
    EXPECT_EQ(stops_text(r->spliced[k]), stops_text(spliced[k])) << k;
    EXPECT_EQ(r->spliced[k].deviation_s, spliced[k].deviation_s) << k;
  }
  EXPECT_NEAR(r->spliced[0].travel_time_s, 10.0 + best, 1e-9);
  EXPECT_NEAR(r->spliced[0].deviation_s, 30.0 - 10.0 - best, 1e-9);
}

}  // namespace
}  // namespace coseek::robot
