// Writing unique estimation / prediction results into the LabelMap (thesis 4.1.1).

#include "coseek/reasoning/label_map_update.hpp"

#include <gtest/gtest.h>

namespace coseek::reasoning {
namespace {

using geometry::Cell;
using geometry::Occupancy;

struct World {
  geometry::Grid2 grid = geometry::Grid2::covering({0.0, 0.0}, {10.0, 10.0}, 0.1);
  std::vector<Occupancy> occ = std::vector<Occupancy>(grid.size(), Occupancy::kFree);
  mapping::LabelMap map{grid};
  std::size_t desk_cells = 0;
  World() {
    // Desk 1 occupies [4, 6] x [4, 5].
    for (int y = 0; y < grid.height; ++y) {
      for (int x = 0; x < grid.width; ++x) {
        const Eigen::Vector2d c = grid.center_of({x, y});
        if (c.x() > 4.0 && c.x() < 6.0 && c.y() > 4.0 && c.y() < 5.0) {
          occ[grid.index({x, y})] = Occupancy::kOccupied;
          map.set_desk_id({x, y}, 1);
          ++desk_cells;
        }
      }
    }
  }
  FmmTravelTimes travel() const {
    FmmTravelTimes t(grid, occ);
    t.set_desk(1, outline_cells(grid, {{4.0, 4.0}, {6.0, 4.0}, {6.0, 5.0}, {4.0, 5.0}}));
    return t;
  }
};

const DeskInfo kDesk{1, {5.0, 4.5}, false};

TEST(LabelMapUpdate, UniqueEstimationMarksDeskAndPath) {
  World w;
  const auto travel = w.travel();
  RouteCandidate c;
  c.steps = {RouteStep::desk(Place::desk(kDesk))};
  const Place origin = Place::point(0, {1.0, 1.0});
  const Place dest = Place::point(1, {9.0, 1.0});
  const auto u = reflect_estimation(w.map, origin, dest, {c}, travel);
  EXPECT_TRUE(u.written);
  EXPECT_FALSE(u.ask_question);
  EXPECT_EQ(u.missing_legs, 0u);
  EXPECT_EQ(u.desk_cells, w.desk_cells);
  EXPECT_GT(u.path_cells, 50u);  // two legs of about 4.3 m at 0.1 m
  // The path starts at the origin and ends at the destination; the desk cells are flagged.
  EXPECT_TRUE(w.map.coverage(w.grid.cell_of({1.0, 1.0})) & mapping::kSearchedByPerson);
  EXPECT_TRUE(w.map.coverage(w.grid.cell_of({9.0, 1.0})) & mapping::kSearchedByPerson);
  EXPECT_TRUE(w.map.coverage(w.grid.cell_of({5.0, 4.5})) & mapping::kSearchedByPerson);
  // Far from the route nothing is flagged, and no prediction flag was written.
  EXPECT_FALSE(w.map.coverage(w.grid.cell_of({1.0, 9.0})) & mapping::kSearchedByPerson);
  EXPECT_EQ(w.map.count(mapping::kPredictedForPerson), 0u);
  EXPECT_EQ(u.reason.thesis_section, "4.1.1");
}

TEST(LabelMapUpdate, SeveralCandidatesAreNotWrittenAndAsk) {
  World w;
  const auto travel = w.travel();
  RouteCandidate a;
  a.steps = {RouteStep::desk(Place::desk(kDesk))};
  RouteCandidate b;  // the direct route
  const auto u = reflect_estimation(w.map, Place::point(0, {1.0, 1.0}), Place::point(1, {9.0, 1.0}),
                                    {a, b}, travel);
  EXPECT_FALSE(u.written);
  EXPECT_TRUE(u.ask_question);
  EXPECT_EQ(u.reason.rule, "several-candidates-ask");
  EXPECT_EQ(w.map.count(mapping::kSearchedByPerson), 0u);
  PredictionCandidate p1, p2;
  p1.stops = {Place::desk(kDesk)};
  p2.stops = {Place::point(5, {9.0, 9.0})};
  const auto pu = reflect_prediction(w.map, Place::point(0, {1.0, 1.0}), {p1, p2}, travel);
  EXPECT_TRUE(pu.ask_question);
  EXPECT_EQ(w.map.count(mapping::kPredictedForPerson), 0u);
}

TEST(LabelMapUpdate, UniquePredictionMarksPredicted) {
  World w;
  const auto travel = w.travel();
  PredictionCandidate p;
  p.stops = {Place::desk(kDesk)};
  const auto u = reflect_prediction(w.map, Place::point(0, {5.0, 1.0}), {p}, travel);
  EXPECT_TRUE(u.written);
  EXPECT_EQ(u.desk_cells, w.desk_cells);
  // The straight walk up from (5, 1) to the desk's lower edge at y = 4: about 30 cells.
  EXPECT_GE(u.path_cells, 25u);
  EXPECT_LE(u.path_cells, 45u);
  EXPECT_TRUE(w.map.coverage(w.grid.cell_of({5.0, 2.5})) & mapping::kPredictedForPerson);
  EXPECT_EQ(w.map.count(mapping::kSearchedByPerson), 0u);
}

}  // namespace
}  // namespace coseek::reasoning
