// Route prediction (thesis 3.3.2) on travel-time tables.

#include "coseek/reasoning/route_prediction.hpp"

#include <gtest/gtest.h>

#include "coseek/core/error.hpp"

namespace coseek::reasoning {
namespace {

const Place kPerson = Place::point(0, {0.0, 0.0});

DeskInfo desk(int id) { return {id, {double(id), 0.0}, false}; }
FrontierInfo frontier(int id, double length_m) { return {id, {0.0, double(id)}, length_m, true}; }
Place d(int id) { return Place::desk(desk(id)); }
Place f(int id) { return Place::frontier(frontier(id, 0.0)); }

std::vector<int> desk_ids(const PredictionCandidate& c) {
  std::vector<int> ids;
  for (const auto& p : c.stops) ids.push_back(p.kind == Place::Kind::kDesk ? p.id : -p.id - 100);
  return ids;
}

RoutePredictionOptions opts() {
  RoutePredictionOptions o;
  o.desk_search_time_s = 2.0;
  o.frontier_time_s_per_m = 0.5;
  return o;
}

TEST(RoutePrediction, ChainsNearestStopsUntilTheHorizon) {
  // Person -> D1 (1 s) -> D2 (2 s from D1) -> F1 (1 s, 4 m long) -> D3.
  TableTravelTimes t;
  t.set_time(kPerson, d(1), 1.0);
  t.set_time(kPerson, d(2), 6.0);
  t.set_time(kPerson, d(3), 9.0);
  t.set_time(kPerson, f(1), 8.0);
  t.set_time(d(1), d(2), 2.0);
  t.set_time(d(1), d(3), 5.0);
  t.set_time(d(1), f(1), 4.0);
  t.set_time(d(2), f(1), 1.0);
  t.set_time(d(2), d(3), 3.0);
  t.set_time(f(1), d(3), 1.0);
  const auto r =
      predict_routes(kPerson, 0.0, {desk(1), desk(2), desk(3)}, {frontier(1, 4.0)}, t, opts());
  EXPECT_DOUBLE_EQ(r.horizon_s, 10.0);
  ASSERT_EQ(r.candidates.size(), 1u);  // D2 at 6 s is 5 s behind D1: no branch
  const auto& c = r.candidates[0];
  // Arrivals: D1 at 1, leaves 3; D2 at 5, leaves 7; F1 at 8, leaves 10 (= horizon): stop there.
  EXPECT_EQ(desk_ids(c), (std::vector<int>{1, 2, -101}));
  ASSERT_EQ(c.arrival_s.size(), 3u);
  EXPECT_DOUBLE_EQ(c.arrival_s[0], 1.0);
  EXPECT_DOUBLE_EQ(c.arrival_s[1], 5.0);
  EXPECT_DOUBLE_EQ(c.arrival_s[2], 8.0);
  EXPECT_DOUBLE_EQ(c.total_time_s, 10.0);
  ASSERT_EQ(r.first_stops.size(), 4u);
  EXPECT_TRUE(r.first_stops[0].same_as(d(1)));
}

TEST(RoutePrediction, SkipsSearchedDesksAndVanishedFrontiers) {
  TableTravelTimes t;
  t.set_time(kPerson, d(1), 1.0);
  t.set_time(kPerson, d(2), 2.0);
  t.set_time(kPerson, f(1), 1.5);
  DeskInfo searched = desk(1);
  searched.searched = true;
  FrontierInfo gone = frontier(1, 1.0);
  gone.exists = false;
  const auto r = predict_routes(kPerson, 0.0, {searched, desk(2)}, {gone}, t, opts());
  ASSERT_EQ(r.first_stops.size(), 1u);
  EXPECT_TRUE(r.first_stops[0].same_as(d(2)));
}

// Nearest first stop D1 at 1 s, a second one D2 at 1 + gap s.
PredictionResult two_starts(double gap_s, double third_gap_s = 100.0) {
  TableTravelTimes t;
  t.set_time(kPerson, d(1), 1.0);
  t.set_time(kPerson, d(2), 1.0 + gap_s);
  t.set_time(kPerson, d(3), 1.0 + third_gap_s);
  t.set_time(d(1), d(2), 1.0);
  t.set_time(d(1), d(3), 2.0);
  t.set_time(d(2), d(3), 1.0);
  return predict_routes(kPerson, 0.0, {desk(1), desk(2), desk(3)}, {}, t, opts());
}

TEST(RoutePrediction, BranchesWithinThreeSecondsInclusive) {
  auto r = two_starts(2.99);
  ASSERT_EQ(r.candidates.size(), 2u);
  EXPECT_TRUE(r.candidates[1].stops.front().same_as(d(2)));
  EXPECT_NEAR(r.candidates[1].first_gap_s, 2.99, 1e-12);
  EXPECT_DOUBLE_EQ(r.candidates[0].first_gap_s, 0.0);
  // Exactly 3 s is "within 3 seconds".
  r = two_starts(3.0);
  ASSERT_EQ(r.candidates.size(), 2u);
  EXPECT_EQ(r.reason.rule, "branch-within-window");
  EXPECT_EQ(r.reason.candidates, (std::vector<std::size_t>{0, 1}));
  EXPECT_DOUBLE_EQ(*r.reason.threshold, 3.0);
  r = two_starts(3.01);
  ASSERT_EQ(r.candidates.size(), 1u);
  ASSERT_TRUE(r.reason.value.has_value());  // the first start left out, and by how much
  EXPECT_NEAR(*r.reason.value, 3.01, 1e-12);
  EXPECT_TRUE(r.candidates[0].stops.front().same_as(d(1)));
  // Third start within the window too; generation stops at the first start beyond it.
  r = two_starts(1.0, 2.5);
  ASSERT_EQ(r.candidates.size(), 3u);
  EXPECT_TRUE(r.candidates[2].stops.front().same_as(d(3)));
  r = two_starts(3.5, 2.5);  // D3 second (2.5 s) branches, D2 at 3.5 s does not
  ASSERT_EQ(r.candidates.size(), 2u);
  EXPECT_TRUE(r.candidates[1].stops.front().same_as(d(3)));
}

TEST(RoutePrediction, BranchWindowAndCandidateCountAreOptions) {
  TableTravelTimes t;
  t.set_time(kPerson, d(1), 1.0);
  t.set_time(kPerson, d(2), 2.0);
  t.set_time(kPerson, d(3), 3.0);
  auto o = opts();
  o.branch_window_s = 1.5;
  EXPECT_EQ(predict_routes(kPerson, 0.0, {desk(1), desk(2), desk(3)}, {}, t, o).candidates.size(),
            2u);
  o.branch_window_s = 3.0;
  o.max_candidates = 2;
  EXPECT_EQ(predict_routes(kPerson, 0.0, {desk(1), desk(2), desk(3)}, {}, t, o).candidates.size(),
            2u);
}

TEST(RoutePrediction, HorizonGrowsWhileThePersonIsUnseen) {
  // A line of desks 1 s apart, each searched for 2 s: one stop every 3 s.
  TableTravelTimes t;
  std::vector<DeskInfo> desks;
  for (int i = 1; i <= 8; ++i) {
    desks.push_back(desk(i));
    t.set_time(kPerson, d(i), 1.0 + 10.0 * (i - 1));
    for (int j = 1; j < i; ++j) t.set_time(d(i), d(j), 1.0 * (i - j) + (i - j > 1 ? 5.0 : 0.0));
  }
  const auto seen = predict_routes(kPerson, 0.0, desks, {}, t, opts());
  const auto unseen = predict_routes(kPerson, 6.0, desks, {}, t, opts());
  EXPECT_DOUBLE_EQ(unseen.horizon_s, 16.0);
  ASSERT_EQ(seen.candidates.size(), 1u);
  ASSERT_EQ(unseen.candidates.size(), 1u);
  // Arrivals at 1, 4, 7, 10, 13, 16 s; a stop is added while the time before it (its arrival
  // minus the 1 s walk) is below the horizon: 4 stops within 10 s, 6 within 16 s.
  EXPECT_EQ(seen.candidates[0].stops.size(), 4u);
  EXPECT_EQ(unseen.candidates[0].stops.size(), 6u);
  EXPECT_DOUBLE_EQ(unseen.candidates[0].arrival_s.back(), 16.0);
  // The unseen prediction extends the seen one (recomputed from the same last position).
  for (std::size_t i = 0; i < seen.candidates[0].stops.size(); ++i) {
    EXPECT_TRUE(seen.candidates[0].stops[i].same_as(unseen.candidates[0].stops[i]));
  }
  EXPECT_THROW((void)predict_routes(kPerson, -1.0, desks, {}, t, opts()), Error);
}

TEST(RoutePrediction, RestartsFromTheStopNearestToAVanishedStartingFrontier) {
  TableTravelTimes t;
  t.set_time(kPerson, f(1), 1.0);
  t.set_time(kPerson, d(1), 3.0);
  t.set_time(kPerson, d(2), 6.0);
  t.set_time(f(1), d(1), 4.0);
  t.set_time(f(1), d(2), 1.0);  // D2 is nearest to where F1 was
  t.set_time(d(1), d(2), 3.0);
  const auto before =
      predict_routes(kPerson, 0.0, {desk(1), desk(2)}, {frontier(1, 2.0)}, t, opts());
  ASSERT_FALSE(before.candidates.empty());
  ASSERT_TRUE(before.candidates[0].stops.front().same_as(f(1)));
  FrontierInfo gone = frontier(1, 2.0);
  gone.exists = false;
  const auto after = restart_after_vanished(before.candidates[0], kPerson, 2.0, {desk(1), desk(2)},
                                            {gone}, t, opts());
  EXPECT_DOUBLE_EQ(after.horizon_s, 12.0);
  EXPECT_EQ(after.reason.rule, "restart-after-vanished-frontier");
  ASSERT_EQ(after.candidates.size(), 1u);
  const auto& c = after.candidates[0];
  ASSERT_GE(c.stops.size(), 2u);
  EXPECT_TRUE(c.stops[0].same_as(d(2)));
  EXPECT_DOUBLE_EQ(c.arrival_s[0], 6.0);  // reached from the person's last position
  EXPECT_TRUE(c.stops[1].same_as(d(1)));
  EXPECT_DOUBLE_EQ(c.arrival_s[1], 11.0);
  // Nothing to restart while the frontier still exists.
  EXPECT_TRUE(restart_after_vanished(before.candidates[0], kPerson, 0.0, {desk(1), desk(2)},
                                     {frontier(1, 2.0)}, t, opts())
                  .candidates.empty());
}

}  // namespace
}  // namespace coseek::reasoning
