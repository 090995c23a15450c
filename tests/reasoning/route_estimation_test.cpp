// Route estimation (thesis 3.3.1), scenario by scenario with travel-time tables.

#include "coseek/reasoning/route_estimation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"

namespace coseek::reasoning {
namespace {

const Place kPrev = Place::point(0, {0.0, 0.0});
const Place kNow = Place::point(1, {10.0, 0.0});

DeskInfo desk(int id, double x = 0.0, double y = 0.0) { return {id, {x, y}, false}; }
FrontierInfo frontier(int id, double x = 0.0, double y = 0.0) { return {id, {x, y}, 1.0, true}; }
Place d(int id) { return Place::desk(desk(id)); }
Place f(int id) { return Place::frontier(frontier(id)); }

bool starts_with(const std::vector<RouteStep>& steps, const std::vector<Place>& prefix) {
  if (steps.size() < prefix.size()) return false;
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    if (steps[i].is_passage() || !steps[i].at.same_as(prefix[i])) return false;
  }
  return true;
}

const TraceEntry* find_entry(const EstimationResult& r, const std::vector<Place>& desks_only) {
  for (const auto& t : r.trace) {
    if (t.steps.size() == desks_only.size() && starts_with(t.steps, desks_only)) return &t;
  }
  return nullptr;
}

// Figure 3.3: two desks, two frontiers, elapsed 10 s. Desk search time 2 s.
struct Figure33 {
  TableTravelTimes table;
  EstimationProblem problem;
  RouteEstimationOptions options;

  explicit Figure33(double d2_to_now_s, double desk_search_s = 2.0) {
    problem.origin = kPrev;
    problem.destination = kNow;
    problem.elapsed_s = 10.0;
    problem.desks = {desk(1), desk(2)};
    problem.frontiers = {frontier(1), frontier(2)};
    options.desk_search_time_s = desk_search_s;
    options.record_trace = true;
    table.set_time(kPrev, kNow, 30.0);  // the direct route is far off
    table.set_time(kPrev, d(1), 2.0);
    table.set_time(kPrev, d(2), 3.0);
    table.set_time(d(1), d(2), 3.0);
    table.set_time(d(1), kNow, 3.0);
    table.set_time(d(2), kNow, d2_to_now_s);
    // Frontiers close to everything, so that orders through them are examined when allowed.
    for (const Place& p : {kPrev, kNow, d(1), d(2)}) {
      table.set_time(p, f(1), 0.5);
      table.set_time(p, f(2), 0.5);
    }
    table.set_time(f(1), f(2), 1.0);
    table.set_min_stay(f(1), f(2), 1.0);
  }
};

TEST(RouteEstimation, Figure33TwoDeskRouteIsCandidateAndSearchHaltsThere) {
  Figure33 s(2.5);  // [D1, D2]: 2 + 2 + 3 + 2 + 2.5 = 11.5 s
  const auto r = estimate_routes(s.problem, s.table, s.options);
  const TraceEntry* e = find_entry(r, {d(1), d(2)});
  ASSERT_NE(e, nullptr);
  EXPECT_DOUBLE_EQ(e->travel_time_s, 11.5);
  EXPECT_EQ(e->outcome, StepOutcome::kCandidate);
  const auto it = std::find_if(r.candidates.begin(), r.candidates.end(), [](const auto& c) {
    return c.steps.size() == 2 && starts_with(c.steps, {d(1), d(2)});
  });
  ASSERT_NE(it, r.candidates.end());
  EXPECT_DOUBLE_EQ(it->travel_time_s, 11.5);
  EXPECT_DOUBLE_EQ(it->deviation_s, 1.5);
  EXPECT_DOUBLE_EQ(it->stay_time_s, 0.0);
  // Halted: no longer visit order through [D1, D2] was examined.
  for (const auto& t : r.trace) {
    EXPECT_FALSE(t.steps.size() > 2 && starts_with(t.steps, {d(1), d(2)}));
  }
  // [D1] alone (7 s) is neither candidate nor pruned, so orders through it are examined.
  const TraceEntry* d1 = find_entry(r, {d(1)});
  ASSERT_NE(d1, nullptr);
  EXPECT_EQ(d1->outcome, StepOutcome::kExtended);
  EXPECT_EQ(r.nodes_visited, r.trace.size());
  EXPECT_EQ(r.cut, EnumerationCut::kNone);
  // The summary counts every outcome of the trace.
  const auto count = [&](StepOutcome o) {
    return std::to_string(std::count_if(r.trace.begin(), r.trace.end(),
                                        [&](const TraceEntry& t) { return t.outcome == o; }));
  };
  EXPECT_EQ(r.reason.rule, "route-estimation");
  EXPECT_DOUBLE_EQ(*r.reason.threshold, 2.0);
  EXPECT_EQ(r.reason.candidates.size(), r.candidates.size());
  EXPECT_NE(r.reason.detail.find(count(StepOutcome::kCandidate) + " candidates, " +
                                 count(StepOutcome::kPrunedOverrun) + " over the time limit, " +
                                 count(StepOutcome::kPrunedStay) + " short of a minimum stay"),
            std::string::npos)
      << r.reason.detail;
}

TEST(RouteEstimation, Figure33ControlLongerOrdersAreExaminedWhenNotHalted) {
  // The same map without desk search time: [D1, D2] takes 7.5 s, is extended, and the trace
  // shows orders through it.
  Figure33 s(2.5, 0.0);
  const auto r = estimate_routes(s.problem, s.table, s.options);
  const TraceEntry* e = find_entry(r, {d(1), d(2)});
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->outcome, StepOutcome::kExtended);
  const bool longer = std::any_of(r.trace.begin(), r.trace.end(), [](const TraceEntry& t) {
    return t.steps.size() > 2 && starts_with(t.steps, {d(1), d(2)});
  });
  EXPECT_TRUE(longer);
}

TEST(RouteEstimation, Figure33TwelveAndAHalfSecondRouteIsPruned) {
  Figure33 s(3.5);  // [D1, D2]: 12.5 s, 25 % over the elapsed time
  const auto r = estimate_routes(s.problem, s.table, s.options);
  const TraceEntry* e = find_entry(r, {d(1), d(2)});
  ASSERT_NE(e, nullptr);
  EXPECT_DOUBLE_EQ(e->travel_time_s, 12.5);
  EXPECT_EQ(e->outcome, StepOutcome::kPrunedOverrun);
  for (const auto& c : r.candidates) EXPECT_FALSE(starts_with(c.steps, {d(1), d(2)}));
  for (const auto& t : r.trace) {
    EXPECT_FALSE(t.steps.size() > 2 && starts_with(t.steps, {d(1), d(2)}));
  }
}

// One desk D between prev and now, direct route unreachable; route time = a + b.
EstimationResult one_desk(double total_s) {
  TableTravelTimes table;
  table.set_time(kPrev, d(1), 1.0);
  table.set_time(d(1), kNow, total_s - 1.0);
  EstimationProblem p{kPrev, kNow, 10.0, {desk(1)}, {}};
  RouteEstimationOptions o;
  o.desk_search_time_s = 0.0;
  o.record_trace = true;
  return estimate_routes(p, table, o);
}

TEST(RouteEstimation, DeskMatchBoundaryAt20Percent) {
  // Above the elapsed time: 19.9 % is a candidate, 20.1 % is pruned.
  auto r = one_desk(11.99);
  ASSERT_EQ(r.candidates.size(), 1u);
  EXPECT_NEAR(r.candidates[0].deviation_s, 1.99, 1e-9);
  r = one_desk(12.01);
  EXPECT_TRUE(r.candidates.empty());
  ASSERT_EQ(r.trace.size(), 2u);  // root (unreachable direct route) + [D1]
  EXPECT_EQ(r.trace[0].outcome, StepOutcome::kUnreachable);
  EXPECT_EQ(r.trace[1].outcome, StepOutcome::kPrunedOverrun);
  // Below the elapsed time: 19.9 % short is a candidate, 20.1 % short is extended (too short).
  r = one_desk(8.01);
  ASSERT_EQ(r.candidates.size(), 1u);
  r = one_desk(7.99);
  EXPECT_TRUE(r.candidates.empty());
  EXPECT_EQ(r.trace[1].outcome, StepOutcome::kExtended);
}

TEST(RouteEstimation, DirectRouteIsACandidateButTheRootIsAlwaysExpanded) {
  TableTravelTimes table;
  table.set_time(kPrev, kNow, 9.5);
  table.set_time(kPrev, d(1), 5.0);
  table.set_time(d(1), kNow, 6.0);
  EstimationProblem p{kPrev, kNow, 10.0, {desk(1)}, {}};
  RouteEstimationOptions o;
  o.desk_search_time_s = 0.0;
  auto r = estimate_routes(p, table, o);
  ASSERT_EQ(r.candidates.size(), 2u);
  EXPECT_TRUE(r.candidates[0].steps.empty());  // deviation 0.5 s before 1 s
  EXPECT_EQ(r.candidates[1].steps.size(), 1u);
  o.direct_route_is_candidate = false;
  r = estimate_routes(p, table, o);
  ASSERT_EQ(r.candidates.size(), 1u);
  EXPECT_EQ(r.candidates[0].steps.size(), 1u);
}

// A passage F1 -> F_exit with known legs prev->F1 = a and F_exit->now = b; elapsed 10 s.
EstimationResult one_passage(double known_s, bool same_frontier, double min_stay_s) {
  TableTravelTimes table;
  table.set_time(kPrev, f(1), 1.0);
  const Place exit = same_frontier ? f(1) : f(2);
  table.set_time(exit, kNow, known_s - 1.0);
  table.set_time(f(2), kNow, same_frontier ? 100.0 : known_s - 1.0);
  table.set_time(kPrev, f(2), 100.0);
  table.set_time(f(1), kNow, same_frontier ? known_s - 1.0 : 100.0);
  table.set_min_stay(f(1), f(2), min_stay_s);
  EstimationProblem p{kPrev, kNow, 10.0, {}, {frontier(1), frontier(2)}};
  RouteEstimationOptions o;
  o.record_trace = true;
  return estimate_routes(p, table, o);
}

std::vector<const RouteCandidate*> passages(const EstimationResult& r, int enter, int exit) {
  std::vector<const RouteCandidate*> out;
  for (const auto& c : r.candidates) {
    if (c.steps.size() == 1 && c.steps[0].is_passage() && c.steps[0].at.id == enter &&
        c.steps[0].exit->id == exit)
      out.push_back(&c);
  }
  return out;
}

TEST(RouteEstimation, SameFrontierNeedsFiveSecondStay) {
  // Leaving and re-entering at F1: minimum stay 5 s (the table default).
  auto r = one_passage(4.9, true, 0.0);
  auto c = passages(r, 1, 1);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0]->stay_time_s, 5.1, 1e-9);
  EXPECT_DOUBLE_EQ(c[0]->min_stay_s, 5.0);
  EXPECT_NEAR(c[0]->travel_time_s, 4.9, 1e-9);
  EXPECT_NEAR(c[0]->deviation_s, 5.1, 1e-9);
  r = one_passage(5.1, true, 0.0);
  EXPECT_TRUE(passages(r, 1, 1).empty());
  const auto pruned = std::find_if(r.trace.begin(), r.trace.end(), [](const TraceEntry& t) {
    return t.steps.size() == 1 && t.steps[0].is_passage() && t.steps[0].exit->id == 1;
  });
  ASSERT_NE(pruned, r.trace.end());
  EXPECT_EQ(pruned->outcome, StepOutcome::kPrunedStay);
}

TEST(RouteEstimation, TwoFrontierPassageMinimumStayBoundary) {
  // F1 -> F2 through the unknown needs 3 s; known legs take 6.9 s or 7.1 s.
  auto r = one_passage(6.9, false, 3.0);
  ASSERT_EQ(passages(r, 1, 2).size(), 1u);
  EXPECT_NEAR(passages(r, 1, 2)[0]->stay_time_s, 3.1, 1e-9);
  r = one_passage(7.1, false, 3.0);
  EXPECT_TRUE(passages(r, 1, 2).empty());
  // A passage route at or over the elapsed time is never a candidate (T < elapsed).
  r = one_passage(10.0, false, 0.0);
  EXPECT_TRUE(passages(r, 1, 2).empty());
}

TEST(RouteEstimation, VanishedFrontiersAreNotUsed) {
  TableTravelTimes table;
  table.set_time(kPrev, f(1), 1.0);
  table.set_time(f(1), kNow, 1.0);
  FrontierInfo gone = frontier(1);
  gone.exists = false;
  const auto r = estimate_routes({kPrev, kNow, 10.0, {}, {gone}}, table);
  EXPECT_TRUE(r.candidates.empty());
  EXPECT_EQ(r.nodes_visited, 1u);
}

TEST(RouteEstimation, NodeBoundCutsAndReports) {
  TableTravelTimes table;
  EstimationProblem p{kPrev, kNow, 100.0, {}, {}};
  for (int i = 0; i < 7; ++i) {
    p.desks.push_back(desk(i));
    table.set_time(kPrev, d(i), 0.1);
    table.set_time(d(i), kNow, 0.1);
    for (int j = 0; j < i; ++j) table.set_time(d(i), d(j), 0.1);
  }
  RouteEstimationOptions o;
  o.desk_search_time_s = 0.0;
  o.max_nodes = 50;
  auto r = estimate_routes(p, table, o);
  EXPECT_EQ(r.cut, EnumerationCut::kNodeLimit);
  EXPECT_EQ(r.nodes_visited, 50u);
  // Unbounded: every ordered subset of 7 desks is examined (sum of 7!/(7-k)!, k = 0..7).
  o.max_nodes = 1000000;
  r = estimate_routes(p, table, o);
  EXPECT_EQ(r.cut, EnumerationCut::kNone);
  EXPECT_EQ(r.nodes_visited, 13700u);
  o.max_candidates = 0;
  r = estimate_routes(p, table, o);
  EXPECT_EQ(r.cut, EnumerationCut::kCandidateLimit);
  // The wall-clock safety net (a bound no enumeration of 13700 orders meets).
  o.max_candidates = 10000;
  o.max_wall_time_s = 1e-12;
  r = estimate_routes(p, table, o);
  EXPECT_EQ(r.cut, EnumerationCut::kTimeLimit);
  EXPECT_LT(r.nodes_visited, 13700u);
}

TEST(RouteEstimation, RejectsNonPositiveElapsedTime) {
  TableTravelTimes table;
  EXPECT_THROW((void)estimate_routes({kPrev, kNow, 0.0, {}, {}}, table), Error);
}

// Brute-force reference: every visit order (distinct desks, each frontier at most once), judged
// by the rules read declaratively: an order is a candidate when it meets the candidate condition
// and no proper non-empty prefix was a candidate, pruned or unreachable.
struct Judged {
  bool candidate = false;
  bool stops_search = false;
};

Judged judge(const std::vector<RouteStep>& steps, const EstimationProblem& p,
             const TravelTimeOracle& t, double search_s) {
  double travel = 0.0, stay_needed = 0.0;
  bool unknown = false;
  Place at = p.origin;
  for (const auto& s : steps) {
    travel += t.time_s(at, s.at);
    if (s.is_passage()) {
      unknown = true;
      stay_needed += t.min_stay_s(s.at, *s.exit);
      at = *s.exit;
    } else {
      travel += search_s;
      at = s.at;
    }
  }
  travel += t.time_s(at, p.destination);
  const double e = p.elapsed_s;
  Judged j;
  j.candidate =
      unknown ? (travel < e && e - travel >= stay_needed) : std::abs(travel - e) < 0.2 * e;
  j.stops_search = j.candidate || travel > 1.2 * e || (unknown && e - travel < stay_needed);
  return j;
}

TEST(RouteEstimation, MatchesBruteForceReferenceOnRandomTables) {
  std::size_t total_candidates = 0, through_unknown = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    coseek::Rng rng(coseek::derive_seed(seed, "estimation-reference"));
    EstimationProblem p;
    p.origin = kPrev;
    p.destination = kNow;
    p.elapsed_s = 8.0 + 8.0 * coseek::uniform01(rng);
    std::vector<Place> all = {kPrev, kNow};
    for (int i = 0; i < 4; ++i) {
      p.desks.push_back(desk(i, 10.0 * coseek::uniform01(rng), 6.0 * coseek::uniform01(rng)));
      all.push_back(Place::desk(p.desks.back()));
    }
    for (int i = 0; i < 2; ++i) {
      p.frontiers.push_back(frontier(i, 2.0 + 6.0 * coseek::uniform01(rng), 2.0));
      all.push_back(Place::frontier(p.frontiers.back()));
    }
    StraightLineTravelTimes line(2.0);
    TableTravelTimes table(&line);
    for (std::size_t a = 0; a < all.size(); ++a)
      for (std::size_t b = 0; b < a; ++b)
        table.set_time(all[a], all[b],
                       line.time_s(all[a], all[b]) * (1.0 + 0.5 * coseek::uniform01(rng)));
    RouteEstimationOptions o;
    o.desk_search_time_s = 1.5;
    o.direct_route_is_candidate = false;
    const auto r = estimate_routes(p, table, o);

    std::vector<RouteStep> elements;
    for (const auto& dk : p.desks) elements.push_back(RouteStep::desk(Place::desk(dk)));
    for (const auto& a : p.frontiers)
      for (const auto& b : p.frontiers)
        elements.push_back(RouteStep::passage(Place::frontier(a), Place::frontier(b)));
    std::vector<std::vector<RouteStep>> expected;
    std::vector<RouteStep> cur;
    std::function<void()> walk = [&]() {
      for (const auto& e : elements) {
        const bool used = std::any_of(cur.begin(), cur.end(), [&](const RouteStep& s) {
          if (e.is_passage() != s.is_passage()) return false;
          if (!e.is_passage()) return s.at.same_as(e.at);
          return s.at.same_as(e.at) || s.at.same_as(*e.exit) || s.exit->same_as(e.at) ||
                 s.exit->same_as(*e.exit);
        });
        if (used) continue;
        cur.push_back(e);
        const Judged j = judge(cur, p, table, o.desk_search_time_s);
        if (j.candidate) expected.push_back(cur);
        if (!j.stops_search) walk();
        cur.pop_back();
      }
    };
    walk();
    ASSERT_EQ(r.candidates.size(), expected.size()) << "seed " << seed;
    total_candidates += r.candidates.size();
    for (const auto& c : r.candidates) through_unknown += c.through_unknown();
    for (const auto& c : r.candidates) {
      const bool found = std::any_of(expected.begin(), expected.end(), [&](const auto& ex) {
        if (ex.size() != c.steps.size()) return false;
        for (std::size_t i = 0; i < ex.size(); ++i) {
          if (!ex[i].at.same_as(c.steps[i].at) || ex[i].is_passage() != c.steps[i].is_passage())
            return false;
          if (ex[i].is_passage() && !ex[i].exit->same_as(*c.steps[i].exit)) return false;
        }
        return true;
      });
      EXPECT_TRUE(found) << "seed " << seed;
    }
    for (std::size_t i = 1; i < r.candidates.size(); ++i)
      EXPECT_LE(r.candidates[i - 1].deviation_s, r.candidates[i].deviation_s);
  }
  // The random tables exercise both kinds of candidate.
  EXPECT_GT(total_candidates, 20u);
  EXPECT_GT(through_unknown, 5u);
  EXPECT_LT(through_unknown, total_candidates);
}

TEST(RouteEstimation, ReestimatesInsideNewAreaAfterFrontierVanished) {
  // Stored: prev -> D1 -> (unknown at F1, back at F1) -> now with 6 s in the unknown.
  RouteCandidate stored;
  stored.steps = {RouteStep::desk(d(1)), RouteStep::passage(f(1), f(1))};
  stored.stay_time_s = 6.0;
  // The map grew over F1: desk 3 appeared behind it; F2 still exists.
  FrontierInfo f1 = frontier(1);
  f1.exists = false;
  TableTravelTimes table;
  table.set_time(f(1), d(3), 1.5);
  table.set_time(f(1), f(2), 50.0);
  table.set_time(d(3), f(2), 50.0);
  RouteEstimationOptions o;
  o.desk_search_time_s = 2.0;
  const auto problem = reestimation_problem(stored, 1, {desk(3)}, {f1, frontier(2)});
  ASSERT_TRUE(problem.has_value());
  EXPECT_EQ(problem->passage_index, 1u);
  EXPECT_TRUE(problem->problem.origin.same_as(f(1)));
  EXPECT_TRUE(problem->problem.destination.same_as(f(1)));
  EXPECT_DOUBLE_EQ(problem->problem.elapsed_s, 6.0);
  ASSERT_EQ(problem->problem.frontiers.size(), 1u);
  EXPECT_EQ(problem->problem.frontiers[0].id, 2);
  const auto r = reestimate_after_vanished(stored, 1, {desk(3)}, {f1, frontier(2)}, table, o);
  ASSERT_TRUE(r.has_value());
  ASSERT_EQ(r->candidates.size(), 1u);  // F1 -> D3 -> F1: 1.5 + 2 + 1.5 = 5 s vs 6 s
  ASSERT_EQ(r->candidates[0].steps.size(), 1u);
  EXPECT_TRUE(r->candidates[0].steps[0].at.same_as(d(3)));
  EXPECT_DOUBLE_EQ(r->candidates[0].travel_time_s, 5.0);
  // Spliced back into the stored route: D1 then D3, all 6 s of stay now explained by travel.
  stored.travel_time_s = 4.0;
  stored.min_stay_s = 5.0;
  const auto full = splice_reestimation(stored, *problem, *r, table);
  ASSERT_EQ(full.size(), 1u);
  ASSERT_EQ(full[0].steps.size(), 2u);
  EXPECT_TRUE(full[0].steps[0].at.same_as(d(1)));
  EXPECT_TRUE(full[0].steps[1].at.same_as(d(3)));
  EXPECT_FALSE(full[0].through_unknown());
  EXPECT_DOUBLE_EQ(full[0].travel_time_s, 9.0);
  EXPECT_DOUBLE_EQ(full[0].deviation_s, 1.0);
  EXPECT_DOUBLE_EQ(full[0].min_stay_s, 0.0);
  // A frontier the candidate does not pass gives nothing to re-estimate.
  EXPECT_FALSE(reestimation_problem(stored, 2, {}, {}).has_value());
}

TEST(RouteEstimation, ReestimationWithTwoFrontiersUsesTheOtherEndAsOrigin) {
  RouteCandidate stored;
  stored.steps = {RouteStep::passage(f(1), f(2))};
  stored.stay_time_s = 4.0;
  const auto p = reestimation_problem(stored, 2, {}, {frontier(1)});
  ASSERT_TRUE(p.has_value());
  EXPECT_TRUE(p->problem.origin.same_as(f(1)));
  EXPECT_TRUE(p->problem.destination.same_as(f(2)));
  ASSERT_EQ(p->problem.frontiers.size(), 1u);
  // The entry F1 vanished instead: the sub-route runs F2 -> ... -> F1 and is reversed on splicing.
  const auto q = reestimation_problem(stored, 1, {desk(4), desk(5)}, {frontier(2)});
  ASSERT_TRUE(q.has_value());
  EXPECT_TRUE(q->problem.origin.same_as(f(2)));
  EXPECT_TRUE(q->problem.destination.same_as(f(1)));
  EstimationResult sub;
  RouteCandidate inner;
  inner.steps = {RouteStep::desk(d(5)), RouteStep::desk(d(4))};  // as found from F2 to F1
  inner.travel_time_s = 3.0;
  sub.candidates = {inner};
  TableTravelTimes table;
  table.set_min_stay(f(1), f(2), 2.0);
  stored.travel_time_s = 5.0;
  stored.min_stay_s = 2.0;
  const auto full = splice_reestimation(stored, *q, sub, table);
  ASSERT_EQ(full.size(), 1u);
  ASSERT_EQ(full[0].steps.size(), 2u);
  EXPECT_TRUE(full[0].steps[0].at.same_as(d(4)));  // entry side first
  EXPECT_TRUE(full[0].steps[1].at.same_as(d(5)));
  EXPECT_DOUBLE_EQ(full[0].travel_time_s, 8.0);
  EXPECT_DOUBLE_EQ(full[0].deviation_s, 1.0);  // elapsed 5 + 4 = 9 s
}

}  // namespace
}  // namespace coseek::reasoning
