// The person model's behaviours beyond walking and sight (docs/person_model.md): what it knows
// of the room, attention and memory, traits per trial, walking toward the robot to ask, and
// choosing again after a dialogue.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "coseek/geometry/angles.hpp"
#include "coseek/sim/person.hpp"
#include "coseek/sim/primitives.hpp"
#include "person_scenes.hpp"

namespace coseek::sim {
namespace {

using namespace coseek::sim::testing;  // NOLINT: the shared scenes

// A 10 m x 6 m room split by a tall wall at x = 3 with a 1.5 m door at its north end; the person
// starts in the west part, 0.5 m from the wall, a desk stands in the east part.
Scene split_room() {
  Scene s = room();
  s.walls.push_back(wall(3.0, 0.0, 3.0, 4.5));
  s.desks = {desk(1, 8.0, 1.5)};
  s.person_start = {2.5, 1.5, geometry::kPi};
  return s;
}

// The walk of a person searching every desk (no apple on any) for `seconds`.
struct Walk {
  std::vector<Eigen::Vector2d> positions;
  std::vector<int> searched;
  double first_explore_s = -1.0;  // travel time of its first exploration goal, by its own map
};

Walk walk(const Scene& s, const PersonOptions& o, double seconds) {
  Target none;
  none.desk_id = 9999;
  EventLog log;
  SimulatedPerson p(s, {none}, o, 3, &log);
  Walk w;
  for (double t = 0.0; t < seconds; t += 0.1) {
    (void)p.step(t, 0.1, robot_away(s));
    w.positions.push_back(p.pose().position());
  }
  w.searched = p.searched_desks();
  for (const Json& j : events(log, "person-chose-desk")) {
    if (j["reason"] == "explore") {
      w.first_explore_s = j["travel_time_s"].get<double>();
      break;
    }
  }
  return w;
}

// Without the floor plan the person explores, meets the dividing wall, goes round it through the
// door and searches the desk; it never stands inside an obstacle (grown by its body radius less
// a cell). Its first exploration goal is no farther by its own estimate than with the floor plan:
// both choose among the same unseen cells, and a plan on open floor is never slower than on the
// true obstacles.
TEST(PersonModel, WithoutTheFloorPlanItPlansOnWhatItHasSeen) {
  const Scene s = split_room();
  PersonOptions o;
  o.view_range_m = 3.0;  // it has to walk to see the far corners
  o.fov_deg = 350.0;     // and sees all round: the nearest unseen cells lie behind the wall
  const ObstacleRaster obstacles = obstacle_raster(s, o);

  o.knows_floor_plan = false;
  const Walk unknown = walk(s, o, 120.0);
  EXPECT_EQ(unknown.searched, std::vector<int>({1}));
  for (const Eigen::Vector2d& p : unknown.positions) {
    ASSERT_FALSE(obstacles.inside(p)) << "(" << p.x() << ", " << p.y() << ")";
  }

  o.knows_floor_plan = true;
  const Walk known = walk(s, o, 120.0);
  EXPECT_EQ(known.searched, std::vector<int>({1}));
  ASSERT_GE(unknown.first_explore_s, 0.0);
  ASSERT_GE(known.first_explore_s, 0.0);
  EXPECT_LE(unknown.first_explore_s, known.first_explore_s);
}

// The robot at desk 1, looking at it, in view (as in person_test's belief test).
RobotAppearance robot_at_desk_1() {
  RobotAppearance r;
  r.pose = {3.5, 2.0, geometry::kPi / 2};
  r.looking_at_desk = 1;
  return r;
}

Scene three_desks() {
  Scene s = room();
  s.desks = {desk(1, 3.5, 3.0), desk(2, 6.0, 3.0), desk(3, 8.5, 3.0)};
  return s;
}

// Noticing is one draw per visit: with probability 0 the robot's search is missed (and logged),
// with 0.5 about half of 400 persons notice it (binomial: 4 standard deviations are 0.1).
TEST(PersonModel, NoticesARobotSearchInViewWithItsAttentionProbability) {
  const Scene s = three_desks();
  PersonOptions o;
  o.notice_probability = 0.0;
  EventLog log;
  SimulatedPerson blind(s, {apple_on(s, 3)}, o, 4, &log);
  for (int k = 0; k < 10; ++k) (void)blind.step(0.1 * k, 0.1, robot_at_desk_1());
  EXPECT_TRUE(events(log, "person-belief").empty());
  EXPECT_EQ(events(log, "person-missed-robot").size(), 1u) << "one visit, one draw";

  o.notice_probability = 0.5;
  int noticed = 0;
  const int n = 400;
  for (int seed = 0; seed < n; ++seed) {
    EventLog l;
    SimulatedPerson p(s, {apple_on(s, 3)}, o, static_cast<std::uint64_t>(seed), &l);
    for (int k = 0; k < 10; ++k) (void)p.step(0.1 * k, 0.1, robot_at_desk_1());
    noticed += events(l, "person-belief").empty() ? 0 : 1;
  }
  EXPECT_NEAR(static_cast<double>(noticed) / n, 0.5, 0.1);

  // The hypothesis of thesis 5.4: allowed to ask, it watches the robot and notices with the
  // raised probability; not allowed, the plain one.
  o.notice_probability = 0.0;
  o.asking_raises_attention = true;
  o.raised_notice_probability = 1.0;
  EventLog watchful_log, plain_log;
  SimulatedPerson watchful(s, {apple_on(s, 3)}, o, 4, &watchful_log);
  watchful.set_may_ask(true);
  SimulatedPerson plain(s, {apple_on(s, 3)}, o, 4, &plain_log);
  (void)watchful.step(0.0, 0.1, robot_at_desk_1());
  (void)plain.step(0.0, 0.1, robot_at_desk_1());
  EXPECT_EQ(events(watchful_log, "person-belief").size(), 1u);
  EXPECT_TRUE(events(plain_log, "person-belief").empty());
}

// A belief is kept for an exponential time of mean memory_mean_s: over 300 persons the mean
// time to forgetting is within 20 % of it (the standard error of the mean is 5.8 %), and the
// forgotten desk is open again (chosen).
TEST(PersonModel, ForgetsWhatItSawAfterAnExponentialTime) {
  const Scene s = three_desks();
  PersonOptions o;
  o.notice_probability = 1.0;
  o.memory_mean_s = 20.0;
  o.other_choice_probability = 0.0;
  double sum_s = 0.0;
  int forgotten = 0;
  const int n = 300;
  for (int seed = 0; seed < n; ++seed) {
    EventLog log;
    SimulatedPerson p(s, {apple_on(s, 3)}, o, static_cast<std::uint64_t>(seed), &log);
    (void)p.step(0.0, 0.1, robot_at_desk_1());
    // The person stands still talking: only the clock runs (sight updates go on).
    p.set_talking(true);
    for (double t = 0.1; t < 400.0; t += 0.1) (void)p.step(t, 0.1, robot_away(s));
    const auto f = events(log, "person-forgot");
    if (f.empty()) continue;
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0]["desk"], 1);
    sum_s += f[0]["t"].get<double>();
    ++forgotten;
  }
  // P(lifetime > 400 s) = exp(-20): all forget (sight updates every 0.25 s add at most that).
  EXPECT_EQ(forgotten, n);
  EXPECT_NEAR(sum_s / forgotten, o.memory_mean_s, 0.2 * o.memory_mean_s);

  // Forgotten, desk 1 is open again: the person searches it before it finds the apple on desk 3;
  // remembering, it leaves desk 1 to the robot.
  for (const double memory_s : {0.0, 1e-3}) {
    o.memory_mean_s = memory_s;
    SimulatedPerson p(s, {apple_on(s, 3)}, o, 1, nullptr);
    (void)p.step(0.0, 0.1, robot_at_desk_1());
    EXPECT_EQ(p.next_desk(), 2) << "believed searched by the robot";
    for (double t = 0.1; t < 120.0; t += 0.1) (void)p.step(t, 0.1, robot_away(s));
    const std::vector<int>& searched = p.searched_desks();
    ASSERT_FALSE(searched.empty());
    EXPECT_EQ(searched.back(), 3) << "found the apple";
    EXPECT_EQ(std::count(searched.begin(), searched.end(), 1), memory_s > 0.0 ? 1 : 0);
  }
}

// Traits are drawn per person from their own stream: never_ask_probability 1 makes a person who
// never asks of its own accord (it still asks back), and the detour is uniform in [0, max].
TEST(PersonModel, TraitsAreDrawnPerPerson) {
  const Scene s = three_desks();
  PersonOptions o;
  o.never_ask_probability = 1.0;
  o.ask_back_probability = 1.0;
  SimulatedPerson mute(s, {apple_on(s, 3)}, o, 4, nullptr);
  RobotAppearance r;
  r.pose = {6.0, 2.0, 0.0};  // in view, 4 m away
  (void)mute.step(0.0, 0.1, r);
  EXPECT_FALSE(mute.traits().asks);
  EXPECT_FALSE(mute.want_to_ask(100.0, r, false));
  EXPECT_TRUE(mute.want_to_ask(100.0, r, true)) << "asking back is another trait";

  o.never_ask_probability = 0.25;
  o.ask_back_probability = 0.5;
  o.ask_back_spread = 0.2;
  o.detour_max_m = 6.0;
  const int n = 600;
  int asks = 0;
  double detour_sum = 0.0;
  for (int seed = 0; seed < n; ++seed) {
    const SimulatedPerson p(s, {}, o, static_cast<std::uint64_t>(seed), nullptr);
    asks += p.traits().asks ? 1 : 0;
    detour_sum += p.traits().detour_m;
    EXPECT_GE(p.traits().detour_m, 0.0);
    EXPECT_LE(p.traits().detour_m, o.detour_max_m);
    EXPECT_GE(p.traits().ask_back_probability, 0.3 - 1e-12);
    EXPECT_LE(p.traits().ask_back_probability, 0.7 + 1e-12);
  }
  // Binomial and uniform means, within 4 standard errors.
  EXPECT_NEAR(static_cast<double>(asks) / n, 0.75, 4.0 * std::sqrt(0.75 * 0.25 / n));
  EXPECT_NEAR(detour_sum / n, 3.0, 4.0 * 6.0 / std::sqrt(12.0 * n));
  // The draws do not touch the person's other stream: the same walk with and without traits.
  PersonOptions plain;
  PersonOptions drawn = plain;
  drawn.never_ask_probability = 0.5;
  EXPECT_EQ(walk(three_desks(), plain, 60.0).positions, walk(three_desks(), drawn, 60.0).positions);
}

// A person who may ask and wants to (exploring) walks toward a robot it sees beyond attention
// range when the walk fits its detour trait, until within range; with no detour it does not.
TEST(PersonModel, WalksTowardARobotBeyondAttentionRangeToAsk) {
  Scene s = room();
  s.walls = {wall(0, 0, 14, 0), wall(14, 0, 14, 4), wall(14, 4, 0, 4), wall(0, 4, 0, 0)};
  s.desks = {desk(1, 12.5, 3.2)};
  s.person_start = {1.0, 2.0, 0.0};
  RobotAppearance r;
  r.pose = {10.0, 1.0, geometry::kPi};  // 9.05 m away, in view
  PersonOptions o;
  o.never_ask_probability = 0.0;
  o.detour_max_m = 100.0;
  o.view_range_m = 12.0;
  EventLog log;
  SimulatedPerson p(s, {apple_on(s, 1)}, o, 2, &log);
  ASSERT_GT(p.traits().detour_m, 3.0);
  p.set_may_ask(true);
  double t = 0.0;
  for (; t < 10.0 && events(log, "person-approach-end").empty(); t += 0.1) {
    (void)p.step(t, 0.1, r);
  }
  ASSERT_EQ(events(log, "person-approach-robot").size(), 1u);
  const auto end = events(log, "person-approach-end");
  ASSERT_EQ(end.size(), 1u);
  EXPECT_EQ(end[0]["outcome"], "in-range");
  EXPECT_LE((p.pose().position() - r.pose.position()).norm(), o.attention_range_m);
  // Within range, it asks.
  EXPECT_TRUE(p.want_to_ask(t, r, false));

  // Not allowed to ask (or no detour in it): it never walks toward the robot.
  EventLog quiet_log;
  SimulatedPerson quiet(s, {apple_on(s, 1)}, o, 2, &quiet_log);
  for (double u = 0.0; u < 10.0; u += 0.1) (void)quiet.step(u, 0.1, r);
  EXPECT_TRUE(events(quiet_log, "person-approach-robot").empty());
}

// thesis 5.4: after a dialogue the person chooses again from where it stands (the choice is
// logged again), but only with rechoose_after_dialogue.
TEST(PersonModel, ChoosesAgainAfterADialogue) {
  const Scene s = three_desks();
  for (const bool rechoose : {false, true}) {
    PersonOptions o;
    o.rechoose_after_dialogue = rechoose;
    EventLog log;
    SimulatedPerson p(s, {apple_on(s, 3)}, o, 4, &log);
    (void)p.step(0.0, 0.1, robot_away(s));
    const std::size_t before = events(log, "person-chose-desk").size();
    p.set_talking(true);
    (void)p.step(0.1, 0.1, robot_away(s));
    p.set_talking(false);
    p.dialogue_ended(0.2);
    (void)p.step(0.2, 0.1, robot_away(s));
    EXPECT_EQ(events(log, "person-chose-desk").size(), before + (rechoose ? 1 : 0));
  }
}

}  // namespace
}  // namespace coseek::sim
