// The scene generator and the desk reachability check.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <utility>
#include <vector>

#include "coseek/core/error.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/scene_generator.hpp"

namespace coseek::sim {
namespace {

Wall wall(double x0, double y0, double x1, double y1, double thickness = 0.1) {
  Wall w;
  w.from = {x0, y0};
  w.to = {x1, y1};
  w.thickness_m = thickness;
  return w;
}

// A 10 m x 6 m room cut at x = 5 by a wall with an opening of `gap_m` centred at y = 3; one desk
// in each half, the robot in the west half.
Scene two_rooms(double gap_m) {
  Scene s;
  s.name = "two_rooms";
  s.walls = {wall(0, 0, 10, 0), wall(10, 0, 10, 6), wall(10, 6, 0, 6), wall(0, 6, 0, 0)};
  // Wall pieces are extended by half their thickness (0.05) at each end.
  s.walls.push_back(wall(5, 0, 5, 3 - gap_m / 2 - 0.05));
  s.walls.push_back(wall(5, 3 + gap_m / 2 + 0.05, 5, 6));
  Desk a;
  a.id = 1;
  a.center = {2.5, 3};
  Desk b;
  b.id = 2;
  b.center = {8, 3};
  s.desks = {a, b};
  s.robot_start = {1, 1, 0};
  s.person_start = {1, 2, 0};
  return s;
}

TEST(Reachability, DoorWidthDecides) {
  // A 1 m opening lets a 0.5 m wide robot through; a 0.45 m one does not.
  const ReachabilityReport open = check_desk_reachability(two_rooms(1.0));
  EXPECT_TRUE(open.ok()) << open.message();
  const ReachabilityReport narrow = check_desk_reachability(two_rooms(0.45));
  EXPECT_FALSE(narrow.ok());
  EXPECT_TRUE(narrow.start_free);
  EXPECT_TRUE(narrow.person_reachable);
  EXPECT_EQ(narrow.unreachable_desks, std::vector<int>{2});
  EXPECT_EQ(narrow.message(), "desk 2 has no viewing spot reachable from robot_start");
  // The reachable area is the west half minus inflated walls: (5 - 0.1 - 0.5) x (6 - 0.1 - 0.5)
  // = 4.4 x 5.4 m, less the inflated desk (1.2 + 0.5) x (0.7 + 0.5) with rounded corners.
  const double desk_inflated = 1.7 * 1.2 - (4 - 3.14159265) * 0.25 * 0.25;
  EXPECT_NEAR(narrow.reachable_area_m2, 4.4 * 5.4 - desk_inflated, 0.6);
}

TEST(Reachability, WalledInDeskFails) {
  Scene office = load_scene(resolve_scene("office"));
  ASSERT_TRUE(check_desk_reachability(office).ok());
  // Four walls 2 m from desk 15's centre box it in: no viewing spot within 1.2 m of its edge.
  const Desk* d = office.find_desk(15);
  ASSERT_NE(d, nullptr);
  const double x = d->center.x(), y = d->center.y(), hx = 1.6, hy = 1.2;
  office.walls.push_back(wall(x - hx, y - hy, x + hx, y - hy));
  office.walls.push_back(wall(x + hx, y - hy, x + hx, y + hy));
  office.walls.push_back(wall(x + hx, y + hy, x - hx, y + hy));
  office.walls.push_back(wall(x - hx, y + hy, x - hx, y - hy));
  const ReachabilityReport r = check_desk_reachability(office);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.unreachable_desks, std::vector<int>{15});
}

TEST(Reachability, ViewDistanceMatters) {
  // A desk against the middle of a long wall: free floor beyond 1.2 m only.
  Scene s = two_rooms(1.0);
  s.desks[0].center = {2.5, 0.4};  // against the south wall (y = 0.05 .. 0.75)
  // Boxes fill the space in front of it up to y = 2.1 (1.35 m from the top's edge).
  Box b;
  b.name = "block";
  b.center = {2.5, 1.43};
  b.size_m = {4.8, 1.36, 1.0};
  s.boxes.push_back(b);
  s.robot_start = {2.5, 4.5, 0};
  s.person_start = {1.5, 4.5, 0};
  ReachabilityOptions near;
  near.view_distance_m = 1.2;
  EXPECT_EQ(check_desk_reachability(s, near).unreachable_desks, std::vector<int>{1});
  ReachabilityOptions far;
  far.view_distance_m = 1.8;
  EXPECT_TRUE(check_desk_reachability(s, far).unreachable_desks.empty());
  // The 1 m block is lower than the camera; a 1.8 m shelf there hides the desk at any distance.
  s.boxes[0].size_m.z() = 1.8;
  EXPECT_EQ(check_desk_reachability(s, far).unreachable_desks, std::vector<int>{1});
}

TEST(Reachability, BlockedStartAndUnreachablePerson) {
  Scene s = two_rooms(0.45);
  s.robot_start = {2.5, 3, 0};  // on desk 1
  const ReachabilityReport r = check_desk_reachability(s);
  EXPECT_FALSE(r.start_free);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.reachable_cells, 0u);
  Scene t = two_rooms(0.45);
  t.person_start = {8, 5, 0};  // in the other room
  const ReachabilityReport q = check_desk_reachability(t);
  EXPECT_TRUE(q.start_free);
  EXPECT_FALSE(q.person_reachable);
}

// ---------------------------------------------------------------------------------------------

TEST(Generator, ManySeedsAndSizesGiveValidScenes) {
  const std::vector<std::pair<int, int>> sizes = {{1, 1}, {6, 1}, {14, 2}, {20, 3}, {32, 4}};
  for (const auto& [desks, rooms] : sizes) {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      SCOPED_TRACE("desks " + std::to_string(desks) + " rooms " + std::to_string(rooms) + " seed " +
                   std::to_string(seed));
      GeneratorOptions o;
      o.seed = seed;
      o.desks = desks;
      o.rooms = rooms;
      const Scene s = generate_scene(o);
      ASSERT_EQ(s.desks.size(), static_cast<std::size_t>(desks));
      // Four outer walls and two pieces (with a door between them) per inner wall.
      EXPECT_EQ(s.walls.size(), static_cast<std::size_t>(4 + 2 * (rooms - 1)));
      std::set<int> ids;
      for (const Desk& d : s.desks) ids.insert(d.id);
      EXPECT_EQ(ids.size(), s.desks.size());
      // The written file validates (load_scene's full validation) and the check passes.
      Scene back;
      ASSERT_NO_THROW(back = parse_scene(scene_to_yaml(s), "generated.yaml"));
      EXPECT_EQ(back.desks.size(), s.desks.size());
      const ReachabilityReport r = check_desk_reachability(back);
      EXPECT_TRUE(r.ok()) << r.message();
      EXPECT_EQ(s.targets.count, std::min(3, desks));
    }
  }
}

TEST(Generator, SameSeedSameYamlOtherSeedOther) {
  GeneratorOptions o;
  o.seed = 42;
  o.desks = 18;
  o.rooms = 3;
  const std::string a = scene_to_yaml(generate_scene(o));
  EXPECT_EQ(scene_to_yaml(generate_scene(o)), a);
  // Hand-readable numbers: no exponents, no float noise such as 4.1400000000000006.
  EXPECT_EQ(a.find("e+"), std::string::npos) << a;
  EXPECT_EQ(a.find("00000"), std::string::npos) << a;
  EXPECT_EQ(a.find("99999"), std::string::npos) << a;
  o.seed = 43;
  EXPECT_NE(scene_to_yaml(generate_scene(o)), a);
}

TEST(Generator, RoomsAreJoinedByDoors) {
  // The person starts near the robot, but every desk in every room must be reachable, which
  // only holds when the door openings join all rooms.
  GeneratorOptions o;
  o.seed = 9;
  o.desks = 24;
  o.rooms = 6;
  const Scene s = generate_scene(o);
  EXPECT_TRUE(check_desk_reachability(s).ok());
  // Closing the doors (one wall across each opening) makes some desks unreachable.
  Scene closed = s;
  for (std::size_t i = 4; i + 1 < s.walls.size(); i += 2) {
    closed.walls.push_back(wall(s.walls[i].to.x(), s.walls[i].to.y(), s.walls[i + 1].from.x(),
                                s.walls[i + 1].from.y(), s.walls[i].thickness_m));
  }
  EXPECT_FALSE(check_desk_reachability(closed).unreachable_desks.empty());
}

TEST(Generator, RejectsImpossibleRequests) {
  GeneratorOptions o;
  o.desks = 0;
  EXPECT_THROW((void)generate_scene(o), Error);
  o.desks = 4;
  o.rooms = 0;
  EXPECT_THROW((void)generate_scene(o), Error);
  o.rooms = 1;
  o.door_width_m = 0.4;
  EXPECT_THROW((void)generate_scene(o), Error);
  // A floor far too small for the desks, and no attempts left to grow it.
  o.door_width_m = 1.0;
  o.desks = 40;
  o.floor_area_per_desk_m2 = 1.0;
  o.max_attempts = 2;
  EXPECT_THROW((void)generate_scene(o), Error);
}

}  // namespace
}  // namespace coseek::sim
