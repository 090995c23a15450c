// plan_action with its optional helpers (the caller's speed map, the viewpoint cache) chooses
// exactly what it chooses without them, over a sequence of map changes near and far from desks.

#include <gtest/gtest.h>

#include "coseek/core/random.hpp"
#include "coseek/geometry/travel_time_field.hpp"
#include "coseek/reasoning/action_planning.hpp"

namespace coseek::reasoning {
namespace {

using geometry::Cell;
using mapping::CellState;

constexpr auto kFree = static_cast<std::uint8_t>(CellState::kFree);
constexpr auto kOccupied = static_cast<std::uint8_t>(CellState::kOccupied);
constexpr auto kUnknown = static_cast<std::uint8_t>(CellState::kUnknown);

struct Room {
  geometry::Grid2 grid = geometry::Grid2::covering({0.0, 0.0}, {12.0, 8.0}, 0.1);
  std::vector<std::uint8_t> states;
  mapping::LabelMap map{grid};
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> desks = {
      {{2.0, 2.0}, {3.2, 2.7}}, {{8.0, 5.0}, {9.2, 5.7}}, {{5.0, 5.5}, {6.2, 6.2}}};

  Room() : states(grid.size(), kFree) {
    for (int y = 0; y < grid.height; ++y) {
      for (int x = 0; x < grid.width; ++x) {
        if (x == 0 || y == 0 || x == grid.width - 1 || y == grid.height - 1)
          states[grid.index({x, y})] = kOccupied;
        if (x > 80 && y < 20) states[grid.index({x, y})] = kUnknown;  // unexplored corner
      }
    }
    for (const auto& [lo, hi] : desks) {
      for (std::size_t i = 0; i < grid.size(); ++i) {
        const Eigen::Vector2d c = grid.center_of(grid.cell_at(i));
        if ((c.array() > lo.array()).all() && (c.array() < hi.array()).all()) states[i] = kOccupied;
      }
    }
    refresh();
  }
  void refresh() {
    map.set_occupancy(grid, states);
    int id = 1;
    for (const auto& [lo, hi] : desks) {
      for (std::size_t i = 0; i < grid.size(); ++i) {
        const Eigen::Vector2d c = grid.center_of(grid.cell_at(i));
        if ((c.array() > lo.array()).all() && (c.array() < hi.array()).all())
          map.set_desk_id(grid.cell_at(i), static_cast<std::uint16_t>(id));
      }
      ++id;
    }
  }
  [[nodiscard]] std::vector<geometry::Occupancy> occupancy() const {
    std::vector<geometry::Occupancy> occ(states.size(), geometry::Occupancy::kUnknown);
    for (std::size_t i = 0; i < states.size(); ++i) {
      if (states[i] == kFree) occ[i] = geometry::Occupancy::kFree;
      if (states[i] == kOccupied) occ[i] = geometry::Occupancy::kOccupied;
    }
    return occ;
  }
};

void expect_same(const PlannedAction& a, const PlannedAction& b, int step) {
  EXPECT_EQ(a.kind, b.kind) << "step " << step;
  EXPECT_EQ(a.target_id, b.target_id) << "step " << step;
  EXPECT_EQ(a.position_m, b.position_m) << "step " << step;
  EXPECT_EQ(a.yaw_rad, b.yaw_rad) << "step " << step;
  EXPECT_EQ(a.tilt_rad, b.tilt_rad) << "step " << step;
  EXPECT_EQ(a.visible_cells, b.visible_cells) << "step " << step;
  EXPECT_EQ(a.gain, b.gain) << "step " << step;
  EXPECT_EQ(a.travel_time_s, b.travel_time_s) << "step " << step;
  EXPECT_EQ(a.reason.detail, b.reason.detail) << "step " << step;
}

TEST(ActionPlanningCache, SameChoiceWithCallerSpeedsAndViewpointCache) {
  Room room;
  ActionPlanningOptions o;
  o.robot_radius_m = 0.2;
  geometry::SpeedOptions so;
  so.nominal_speed_mps = o.robot_speed_mps;
  so.inflation_radius_m = o.robot_radius_m;
  ViewpointCache cache;
  coseek::Rng rng(coseek::derive_seed(7, "planning-cache-test"));
  int object_steps = 0;
  for (int step = 0; step < 30; ++step) {
    // A change: an obstacle appears or goes (near a desk or anywhere), part of a desk is seen,
    // or the unknown corner is explored a little.
    const double u = coseek::uniform01(rng);
    const int x = 1 + static_cast<int>(coseek::uniform01(rng) * (room.grid.width - 2));
    const int y = 1 + static_cast<int>(coseek::uniform01(rng) * (room.grid.height - 2));
    if (u < 0.4) {
      for (int dy = 0; dy < 3; ++dy) {
        for (int dx = 0; dx < 3; ++dx) {
          const Cell c{std::min(x + dx, room.grid.width - 2),
                       std::min(y + dy, room.grid.height - 2)};
          if (room.map.desk_id(c) == 0)
            room.states[room.grid.index(c)] = u < 0.25 ? kOccupied : kFree;
        }
      }
    } else if (u < 0.6) {
      for (int k = 0; k < 3; ++k) room.states[room.grid.index({81 + step % 39, k + 1})] = kFree;
    }
    room.refresh();
    if (u >= 0.6 && u < 0.8) {
      // Some of one desk seen by the robot (coverage, not states).
      const Eigen::Vector2d p = room.desks[step % 3].first;
      room.map.mark_disc(p, 0.1 * (step % 7), mapping::kSeenByRobot);
    }
    const Eigen::Vector2d robot(1.0 + 10.0 * coseek::uniform01(rng),
                                1.0 + 6.0 * coseek::uniform01(rng));
    const geometry::SpeedMap speeds(room.grid, room.occupancy(), so);
    PlanningInput plain{&room.map, {}, robot, nullptr};
    PlanningInput helped = plain;
    helped.speeds = &speeds;
    helped.viewpoint_cache = &cache;
    const PlannedAction a = plan_action(plain, o);
    const PlannedAction b = plan_action(helped, o);
    expect_same(a, b, step);
    if (a.kind == ActionKind::kObjectExploration) ++object_steps;
  }
  EXPECT_GT(object_steps, 10);
  // Unchanged desks kept their counts; changed ones were scored again.
  EXPECT_GT(cache.stats().reused, 0u);
  EXPECT_GT(cache.stats().scored, 0u);
}

TEST(ActionPlanningCache, MismatchedSpeedMapIsIgnored) {
  Room room;
  ActionPlanningOptions o;
  geometry::SpeedOptions so;
  so.nominal_speed_mps = 2.0 * o.robot_speed_mps;  // not the planner's speed: must not be used
  so.inflation_radius_m = o.robot_radius_m;
  const geometry::SpeedMap speeds(room.grid, room.occupancy(), so);
  PlanningInput plain{&room.map, {}, {6.0, 1.5}, nullptr};
  PlanningInput helped = plain;
  helped.speeds = &speeds;
  expect_same(plan_action(plain, o), plan_action(helped, o), 0);
}

}  // namespace
}  // namespace coseek::reasoning
