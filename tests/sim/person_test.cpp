#include "coseek/sim/person.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "coseek/core/error.hpp"
#include "coseek/geometry/angles.hpp"
#include "coseek/sim/primitives.hpp"
#include "person_scenes.hpp"

namespace coseek::sim {
namespace {

using namespace coseek::sim::testing;  // NOLINT: the shared scenes

Scene shipped(const std::string& name) {
  return load_scene(std::string(COSEEK_SOURCE_DIR) + "/datasets/scenes/" + name + ".yaml");
}

TEST(SimulatedPerson, SeesDeskInFrontNotBehindTallBoxOrOutOfView) {
  Scene s = room();
  s.desks = {desk(1, 4.0, 3.0),   // straight ahead
             desk(2, 6.0, 3.0),   // behind desk 1: desks do not occlude
             desk(3, 4.0, 5.0),   // ahead-left, behind a tall shelf
             desk(4, 8.0, 0.9)};  // ahead-right, behind a low box (does not occlude)
  s.boxes = {box(3.2, 4.0, 2.4, 0.3, 1.8), box(5.0, 1.6, 0.3, 1.0, 0.9)};
  // A desk behind the person (it faces +x): outside the 110 degree field of view.
  s.person_start = {2.5, 3.0, 0.0};
  s.desks.push_back(desk(5, 0.8, 3.0));
  EventLog log;
  PersonOptions o;
  SimulatedPerson p(s, {apple_on(s, 1)}, o, 1, &log);
  (void)p.step(0.0, 0.1, robot_away(s));
  const std::set<int> seen = seen_desks(log);
  EXPECT_TRUE(seen.count(1));
  EXPECT_TRUE(seen.count(2));
  EXPECT_FALSE(seen.count(3)) << "a tall shelf stands between";
  EXPECT_TRUE(seen.count(4)) << "a low box does not occlude";
  EXPECT_FALSE(seen.count(5)) << "behind the person";

  // With a narrow view range the far desks are not seen either.
  EventLog log2;
  o.view_range_m = 2.0;
  SimulatedPerson near(s, {apple_on(s, 1)}, o, 1, &log2);
  (void)near.step(0.0, 0.1, robot_away(s));
  EXPECT_EQ(seen_desks(log2), std::set<int>({1}));
}

TEST(SimulatedPerson, FindsAppleOnSearchedDeskAndStops) {
  Scene s = room();
  s.desks = {desk(1, 4.0, 3.0), desk(2, 7.5, 4.5)};
  EventLog log;
  PersonOptions o;
  SimulatedPerson p(s, {apple_on(s, 2)}, o, 3, &log);
  bool found = false;
  double t = 0.0;
  for (; t < 120.0 && !found; t += 0.1) {
    const PersonStepResult r = p.step(t, 0.1, robot_away(s));
    for (int d : r.searched_desks) EXPECT_TRUE(d == 1 || d == 2);
    if (!r.found_targets.empty()) {
      EXPECT_EQ(r.found_targets, std::vector<std::size_t>{0});
      EXPECT_FALSE(r.searched_desks.empty());
      EXPECT_EQ(r.searched_desks.back(), 2);
      found = true;
    }
  }
  ASSERT_TRUE(found);
  // Desk 1 is nearer: searched first (the random choice needs two open desks and a draw).
  EXPECT_EQ(p.searched_desks().front(), 1);
  EXPECT_EQ(events(log, "person-found-target").size(), 1u);
  // Searching takes search_time_s, during which it stands still.
  const auto starts = events(log, "person-search-start");
  const auto ends = events(log, "person-search-end");
  ASSERT_EQ(starts.size(), ends.size());
  for (std::size_t i = 0; i < starts.size(); ++i) {
    EXPECT_NEAR(ends[i]["t"].get<double>() - starts[i]["t"].get<double>(), o.search_time_s, 0.11);
    // The spot is within search_distance_m of the desk's edge.
    const Desk* d = s.find_desk(starts[i]["desk"].get<int>());
    const Eigen::Vector2d at(starts[i]["position"][0].get<double>(),
                             starts[i]["position"][1].get<double>());
    EXPECT_LE((at - d->center).norm(), o.search_distance_m + 0.5 * d->size_m.norm());
  }
  // All apples found: it stays where it is.
  const geometry::Pose2 before = p.pose();
  for (int k = 0; k < 20; ++k) (void)p.step(t + 0.1 * k, 0.1, robot_away(s));
  EXPECT_EQ(p.pose().x, before.x);
  EXPECT_EQ(p.pose().y, before.y);
}

TEST(SimulatedPerson, NeverSearchesDeskItCannotReach) {
  Scene s = room();
  s.desks = {desk(1, 4.0, 3.0), desk(2, 8.0, 3.0), desk(3, 6.0, 1.5)};
  // Desk 2 is boxed in by four walls, no door.
  s.walls.push_back(wall(7.0, 2.2, 9.0, 2.2));
  s.walls.push_back(wall(9.0, 2.2, 9.0, 3.8));
  s.walls.push_back(wall(9.0, 3.8, 7.0, 3.8));
  s.walls.push_back(wall(7.0, 3.8, 7.0, 2.2));
  EventLog log;
  SimulatedPerson p(s, {apple_on(s, 2)}, PersonOptions{}, 5, &log);
  for (double t = 0.0; t < 200.0; t += 0.1) {
    const PersonStepResult r = p.step(t, 0.1, robot_away(s));
    for (int d : r.searched_desks) EXPECT_NE(d, 2);
    EXPECT_TRUE(r.found_targets.empty());
  }
  std::vector<int> searched = p.searched_desks();
  std::sort(searched.begin(), searched.end());
  EXPECT_EQ(searched, std::vector<int>({1, 3}));
  // Behind tall walls it is never seen, so never chosen either.
  for (const Json& j : events(log, "person-chose-desk")) EXPECT_NE(j["desk"], 2);
}

// Every position lies on free floor: outside every obstacle grown by the body radius (less one
// cell of the walking raster), checked on a fine raster; the distance is the sum of the steps.
// With the floor plan and without it (it then meets walls as it sees them, or bumps into them).
TEST(SimulatedPerson, NeverWalksThroughWallsOnTheOffice) {
  for (const bool knows_floor_plan : {true, false}) {
    SCOPED_TRACE(knows_floor_plan ? "knows the floor plan" : "plans on what it has seen");
    const Scene s = shipped("office");
    PersonOptions o;
    o.knows_floor_plan = knows_floor_plan;
    const ObstacleRaster obstacles = obstacle_raster(s, o);
    // No apple on any desk (a desk id that does not exist): the person searches everything.
    Target none;
    none.desk_id = 9999;
    EventLog log;
    SimulatedPerson p(s, {none}, o, 11, &log);
    Eigen::Vector2d last = p.pose().position();
    double walked = 0.0;
    for (double t = 0.0; t < 400.0; t += 0.1) {
      (void)p.step(t, 0.1, robot_away(s));
      const Eigen::Vector2d now = p.pose().position();
      const double step = (now - last).norm();
      EXPECT_LE(step, o.speed_mps * 0.1 + 1e-9);
      walked += step;
      ASSERT_FALSE(obstacles.inside(now))
          << "at t=" << t << " (" << now.x() << ", " << now.y() << ")";
      last = now;
    }
    EXPECT_NEAR(p.distance_m(), walked, 1e-6);
    // It searched every desk of the office (all reachable) exactly once.
    std::vector<int> searched = p.searched_desks();
    std::sort(searched.begin(), searched.end());
    EXPECT_EQ(searched.size(), s.desks.size());
    EXPECT_EQ(std::set<int>(searched.begin(), searched.end()).size(), searched.size());
    EXPECT_GT(p.distance_m(), 20.0);
  }
}

TEST(SimulatedPerson, AnswersDidYouSearchHereTruthfully) {
  Scene s = room();
  s.desks = {desk(1, 3.0, 3.0), desk(2, 6.0, 1.2), desk(3, 8.5, 4.8)};
  PersonOptions o;
  o.answer_error_rate = 0.0;
  o.other_choice_probability = 0.0;
  EventLog log;
  SimulatedPerson p(s, {apple_on(s, 3)}, o, 7, &log);
  double t = 0.0;
  while (t < 100.0 && p.searched_desks().size() < 2) {
    (void)p.step(t, 0.1, robot_away(s));
    t += 0.1;
  }
  ASSERT_EQ(p.searched_desks().size(), 2u);
  const auto ends = events(log, "person-search-end");
  ASSERT_EQ(ends.size(), 2u);
  const int first = ends[0]["desk"].get<int>();
  const int second = ends[1]["desk"].get<int>();
  const double first_end = ends[0]["t"].get<double>();
  auto ask = [&](int desk_id, double from_s, double to_s) {
    RobotQuestion q;
    reasoning::DidYouSearchHere here;
    here.point_m = s.find_desk(desk_id)->center + Eigen::Vector2d(0.3, -0.2);
    q.question = here;
    q.about_from_s = from_s;
    q.about_to_s = to_s;
    return p.answer(q, s.robot_start.position(), t);
  };
  EXPECT_TRUE(std::holds_alternative<reasoning::Yes>(ask(first, 0.0, t)));
  EXPECT_TRUE(std::holds_alternative<reasoning::Yes>(ask(second, 0.0, t)));
  // Not yet searched desk: No.
  EXPECT_TRUE(std::holds_alternative<reasoning::No>(ask(3, 0.0, t)));
  // The second desk was searched after the first search ended: No about the time before.
  EXPECT_TRUE(std::holds_alternative<reasoning::No>(ask(second, 0.0, first_end - 1.0)));
  EXPECT_TRUE(std::holds_alternative<reasoning::Yes>(ask(first, 0.0, first_end - 1.0)));
  // Every answer is logged.
  EXPECT_EQ(events(log, "person-answer").size(), 5u);
}

TEST(SimulatedPerson, PointsTowardNextAndLastDesk) {
  Scene s = room();
  s.desks = {desk(1, 3.0, 3.0), desk(2, 7.0, 5.0)};
  PersonOptions o;
  o.answer_error_rate = 0.0;
  o.pointing_noise_deg = 0.0;
  o.other_choice_probability = 0.0;
  SimulatedPerson p(s, {apple_on(s, 2)}, o, 2, nullptr);
  double t = 0.0;
  while (t < 60.0 && p.searched_desks().empty()) {
    (void)p.step(t, 0.1, robot_away(s));
    t += 0.1;
  }
  ASSERT_EQ(p.searched_desks(), std::vector<int>{1});
  (void)p.step(t, 0.1, robot_away(s));  // chooses desk 2
  ASSERT_EQ(p.next_desk(), 2);
  const Eigen::Vector2d at = p.pose().position();
  RobotQuestion next;
  next.question = reasoning::WhereWillYouSearchNext{};
  const auto a = p.answer(next, s.robot_start.position(), t);
  ASSERT_TRUE(std::holds_alternative<reasoning::PointedDirection>(a));
  EXPECT_NEAR(std::get<reasoning::PointedDirection>(a).yaw_rad,
              geometry::bearing(at, s.find_desk(2)->center), 1e-9);
  RobotQuestion past;
  past.question = reasoning::WhereDidYouSearch{};
  past.about_from_s = 0.0;
  past.about_to_s = t;
  const auto b = p.answer(past, s.robot_start.position(), t);
  ASSERT_TRUE(std::holds_alternative<reasoning::PointedDirection>(b));
  EXPECT_NEAR(std::get<reasoning::PointedDirection>(b).yaw_rad,
              geometry::bearing(at, s.find_desk(1)->center), 1e-9);
}

TEST(SimulatedPerson, BelievesRobotSearchedOnlyWhenSeenOrTold) {
  Scene s = room();
  s.desks = {desk(1, 3.5, 3.0), desk(2, 6.0, 3.0), desk(3, 8.5, 3.0)};
  PersonOptions o;
  o.other_choice_probability = 0.0;
  EventLog log;
  SimulatedPerson p(s, {apple_on(s, 3)}, o, 4, &log);
  // The robot at desk 1, looking at it, in view: desk 1 counts as searched by the robot.
  RobotAppearance r;
  r.pose = {3.5, 2.0, geometry::kPi / 2};
  r.looking_at_desk = 1;
  (void)p.step(0.0, 0.1, r);
  auto beliefs = events(log, "person-belief");
  ASSERT_EQ(beliefs.size(), 1u);
  EXPECT_EQ(beliefs[0]["desk"], 1);
  EXPECT_EQ(beliefs[0]["source"], "saw");
  EXPECT_EQ(p.next_desk(), 2) << "skips the desk the robot searched";
  // Told: "Where will you search?" answered by pointing at desk 2: the person avoids it.
  RobotReply reply;
  reply.answer.kind = reasoning::RobotAnswer::Kind::kPoint;
  reply.indicated_points_m = {s.find_desk(2)->center + Eigen::Vector2d(0, -1.0)};
  p.hear(reasoning::WhereWillYouSearch{}, reply, 0.1);
  (void)p.step(0.1, 0.1, robot_away(s));
  EXPECT_EQ(p.next_desk(), 3);
  beliefs = events(log, "person-belief");
  ASSERT_EQ(beliefs.size(), 2u);
  EXPECT_EQ(beliefs[1]["desk"], 2);
  EXPECT_EQ(beliefs[1]["source"], "told");
  EXPECT_EQ(beliefs[1]["belief"], "robot-will-search");
  // The robot out of view (behind the person) looking at desk 3: no belief.
  SimulatedPerson q(s, {apple_on(s, 3)}, o, 4, &log);
  RobotAppearance behind;
  behind.pose = {0.5, 3.0, 0.0};
  behind.looking_at_desk = 1;
  const std::size_t before = events(log, "person-belief").size();
  (void)q.step(0.0, 0.1, behind);
  EXPECT_EQ(events(log, "person-belief").size(), before);
}

TEST(SimulatedPerson, AsksAboutItsNextDeskWhenRobotInViewWithCooldown) {
  Scene s = room();
  s.desks = {desk(1, 3.5, 3.0), desk(2, 7.0, 4.5)};
  PersonOptions o;
  o.other_choice_probability = 0.0;
  o.pointing_noise_deg = 0.0;
  EventLog log;
  SimulatedPerson p(s, {apple_on(s, 2)}, o, 4, &log);
  RobotAppearance r;
  r.pose = {6.0, 2.0, 0.0};  // in view, 5 m away
  (void)p.step(0.0, 0.1, r);
  ASSERT_EQ(p.next_desk(), 1);
  const auto q = p.want_to_ask(0.1, r, false);
  ASSERT_TRUE(q);
  ASSERT_TRUE(std::holds_alternative<reasoning::HaveYouSearchedThere>(*q));
  EXPECT_NEAR(std::get<reasoning::HaveYouSearchedThere>(*q).pointing_yaw_rad,
              geometry::bearing(p.pose().position(), s.find_desk(1)->center), 1e-9);
  // Cooldown: no second question right away.
  EXPECT_FALSE(p.want_to_ask(0.2, r, false));
  // Beyond the attention range: none.
  RobotAppearance far = r;
  far.pose = {9.5, 5.5, 0.0};
  EXPECT_FALSE(p.want_to_ask(100.0, far, false));
  // "Yes, I have searched there": desk 1 becomes the robot's, the person re-chooses.
  RobotReply yes;
  yes.answer.kind = reasoning::RobotAnswer::Kind::kYes;
  p.hear(*q, yes, 0.2);
  (void)p.step(0.2, 0.1, r);
  EXPECT_EQ(p.next_desk(), 2);
}

TEST(SimulatedPerson, QuestionCooldownCountsFromTheEndOfTheDialogue) {
  Scene s = room();
  s.desks = {desk(1, 3.5, 3.0), desk(2, 7.0, 4.5)};
  PersonOptions o;
  o.other_choice_probability = 0.0;
  EventLog log;
  SimulatedPerson p(s, {apple_on(s, 2)}, o, 4, &log);
  RobotAppearance r;
  r.pose = {6.0, 2.0, 0.0};
  (void)p.step(0.0, 0.1, r);
  const auto q = p.want_to_ask(0.1, r, false);
  ASSERT_TRUE(q);
  RobotReply yes;
  yes.answer.kind = reasoning::RobotAnswer::Kind::kYes;
  p.hear(*q, yes, 0.2);
  (void)p.step(0.2, 0.1, r);
  ASSERT_EQ(p.next_desk(), 2);  // uncertain: worth a question once the cooldown has passed
  // The dialogue lasted until 20 s: 30 s after the question's start is only 15 s after its end.
  p.dialogue_ended(20.0);
  EXPECT_FALSE(p.want_to_ask(35.0, r, false));
  EXPECT_FALSE(p.want_to_ask(49.9, r, false));
  const auto next = p.want_to_ask(50.0, r, false);
  ASSERT_TRUE(next);
  EXPECT_TRUE(std::holds_alternative<reasoning::HaveYouSearchedThere>(*next));
  // Asking back right after answering the robot is not held by the cooldown (thesis 5.4).
  PersonOptions always = o;
  always.ask_back_probability = 1.0;
  SimulatedPerson b(s, {apple_on(s, 2)}, always, 4, nullptr);
  (void)b.step(0.0, 0.1, r);
  b.dialogue_ended(0.1);
  EXPECT_TRUE(b.want_to_ask(0.1, r, true));
}

TEST(SimulatedPerson, SameSeedSameTrajectoryAndLog) {
  const Scene s = shipped("office");
  const std::vector<Target> targets = place_targets(s, 42);
  auto run = [&](std::uint64_t seed) {
    EventLog log;
    PersonOptions o;
    o.other_choice_probability = 0.5;  // exercise the random stream
    SimulatedPerson p(s, targets, o, seed, &log);
    std::vector<double> xy;
    for (double t = 0.0; t < 150.0; t += 0.1) {
      (void)p.step(t, 0.1, robot_away(s));
      xy.push_back(p.pose().x);
      xy.push_back(p.pose().y);
    }
    RobotQuestion q;
    q.question = reasoning::WhereDidYouSearch{};
    q.about_to_s = 150.0;
    (void)p.answer(q, s.robot_start.position(), 150.0);
    return std::make_pair(xy, log.text());
  };
  const auto a = run(9), b = run(9), c = run(10);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  EXPECT_NE(a.second, c.second);
}

TEST(SimulatedPerson, StartInsideObstacleIsAnError) {
  Scene s = room();
  s.desks = {desk(1, 4.0, 3.0)};
  s.person_start = {4.0, 3.0, 0.0};
  EXPECT_THROW(SimulatedPerson(s, {}, PersonOptions{}, 1, nullptr), Error);
}

}  // namespace
}  // namespace coseek::sim
