#include "coseek/reasoning/route_estimation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "coseek/geometry/error.hpp"

namespace coseek::reasoning {

bool RouteCandidate::through_unknown() const {
  return std::any_of(steps.begin(), steps.end(), [](const RouteStep& s) { return s.is_passage(); });
}

std::vector<Place> RouteCandidate::stops() const {
  std::vector<Place> out;
  for (const auto& s : steps) {
    out.push_back(s.at);
    if (s.is_passage() && !s.exit->same_as(s.at)) out.push_back(*s.exit);
  }
  return out;
}

const char* to_string(StepOutcome o) {
  switch (o) {
    case StepOutcome::kCandidate:
      return "candidate";
    case StepOutcome::kPrunedOverrun:
      return "pruned-overrun";
    case StepOutcome::kPrunedStay:
      return "pruned-stay";
    case StepOutcome::kUnreachable:
      return "unreachable";
    case StepOutcome::kExtended:
      return "extended";
  }
  return "?";
}

const char* to_string(EnumerationCut c) {
  switch (c) {
    case EnumerationCut::kNone:
      return "none";
    case EnumerationCut::kNodeLimit:
      return "node-limit";
    case EnumerationCut::kTimeLimit:
      return "time-limit";
    case EnumerationCut::kCandidateLimit:
      return "candidate-limit";
  }
  return "?";
}

namespace {

using Clock = std::chrono::steady_clock;

// Everything the recursion shares.
struct Search {
  const EstimationProblem& problem;
  const TravelTimeOracle& travel;
  const RouteEstimationOptions& options;
  std::vector<RouteStep> elements;  // desks, then passages (enter, exit)
  std::vector<int> desk_of;         // element -> desk index, -1 for passages
  std::vector<int> enter_of, exit_of;
  EstimationResult result;
  Clock::time_point start = Clock::now();
  bool stop = false;

  // Per-element usage: each desk and each frontier at most once on a route.
  std::vector<bool> desk_used, frontier_used;
  std::vector<RouteStep> current;
};

// The last place the person was at after `s` (the exit frontier of a passage).
const Place& end_of(const RouteStep& s) { return s.is_passage() ? *s.exit : s.at; }

struct Evaluation {
  double travel_s = 0.0;
  double min_stay_s = 0.0;
  bool through_unknown = false;
};

// Travel time of a whole visit order from origin to destination (thesis 3.3.1).
Evaluation evaluate(const Search& s, const std::vector<RouteStep>& steps) {
  Evaluation e;
  const Place* at = &s.problem.origin;
  for (const auto& step : steps) {
    e.travel_s += s.travel.time_s(*at, step.at);
    if (step.is_passage()) {
      // thesis 3.3.1: inside the unknown only a minimum stay is known.
      e.through_unknown = true;
      e.min_stay_s += s.travel.min_stay_s(step.at, *step.exit);
    } else {
      e.travel_s += s.options.desk_search_time_s;
    }
    at = &end_of(step);
  }
  e.travel_s += s.travel.time_s(*at, s.problem.destination);
  return e;
}

void record(Search& s, const Evaluation& e, StepOutcome outcome) {
  if (!s.options.record_trace) return;
  TraceEntry t;
  t.steps = s.current;
  t.travel_time_s = e.travel_s;
  t.stay_time_s = e.through_unknown ? s.problem.elapsed_s - e.travel_s : 0.0;
  t.min_stay_s = e.min_stay_s;
  t.outcome = outcome;
  s.result.trace.push_back(std::move(t));
}

bool out_of_budget(Search& s) {
  if (s.stop) return true;
  if (s.result.nodes_visited >= s.options.max_nodes) {
    s.result.cut = EnumerationCut::kNodeLimit;
    s.stop = true;
  } else if (s.options.max_wall_time_s > 0.0 &&
             std::chrono::duration<double>(Clock::now() - s.start).count() >
                 s.options.max_wall_time_s) {
    s.result.cut = EnumerationCut::kTimeLimit;
    s.stop = true;
  } else if (s.result.candidates.size() >= s.options.max_candidates) {
    s.result.cut = EnumerationCut::kCandidateLimit;
    s.stop = true;
  }
  return s.stop;
}

// Examines s.current; returns whether longer visit orders through it are to be examined.
bool examine_order(Search& s);
bool examine(Search& s) {
  // The root (the direct route) is always expanded: the halting and pruning rules apply to
  // combinations of desks and frontiers.
  const bool extend = examine_order(s);
  return s.current.empty() || extend;
}
bool examine_order(Search& s) {
  ++s.result.nodes_visited;
  const Evaluation e = evaluate(s, s.current);
  const double elapsed = s.problem.elapsed_s;
  const bool root = s.current.empty();
  if (!std::isfinite(e.travel_s) || !std::isfinite(e.min_stay_s)) {
    record(s, e, StepOutcome::kUnreachable);
    return false;
  }
  const double stay = elapsed - e.travel_s;
  bool candidate = false;
  if (!e.through_unknown) {
    // thesis 3.3.1: desks only: halt when |T - elapsed| < 20 % of elapsed.
    candidate = std::abs(e.travel_s - elapsed) < s.options.desk_match_fraction * elapsed &&
                (!root || s.options.direct_route_is_candidate);
  } else {
    // thesis 3.3.1: through a frontier: conclude when T < elapsed and the stay time reaches the
    // minimum stay time.
    candidate = e.travel_s < elapsed && stay >= e.min_stay_s;
  }
  if (candidate) {
    RouteCandidate c;
    c.steps = s.current;
    c.travel_time_s = e.travel_s;
    c.stay_time_s = e.through_unknown ? stay : 0.0;
    c.min_stay_s = e.min_stay_s;
    c.deviation_s = std::abs(elapsed - e.travel_s);
    s.result.candidates.push_back(std::move(c));
    record(s, e, StepOutcome::kCandidate);
    return false;
  }
  // thesis 3.3.1: terminate when T exceeds elapsed by more than 20 %.
  if (e.travel_s > (1.0 + s.options.overrun_fraction) * elapsed) {
    record(s, e, StepOutcome::kPrunedOverrun);
    return false;
  }
  // thesis 3.3.1: halt when the order passes a frontier with less than the minimum stay.
  if (e.through_unknown && stay < e.min_stay_s) {
    record(s, e, StepOutcome::kPrunedStay);
    return false;
  }
  record(s, e, StepOutcome::kExtended);
  return true;
}

void recurse(Search& s) {
  if (out_of_budget(s)) return;
  if (!examine(s)) return;
  for (std::size_t i = 0; i < s.elements.size(); ++i) {
    if (s.stop) return;
    const int d = s.desk_of[i];
    if (d >= 0) {
      if (s.desk_used[d]) continue;
      s.desk_used[d] = true;
      s.current.push_back(s.elements[i]);
      recurse(s);
      s.current.pop_back();
      s.desk_used[d] = false;
    } else {
      const int a = s.enter_of[i], b = s.exit_of[i];
      if (s.frontier_used[a] || s.frontier_used[b]) continue;
      s.frontier_used[a] = s.frontier_used[b] = true;
      s.current.push_back(s.elements[i]);
      recurse(s);
      s.current.pop_back();
      s.frontier_used[a] = s.frontier_used[b] = false;
    }
  }
}

}  // namespace

EstimationResult estimate_routes(const EstimationProblem& problem, const TravelTimeOracle& travel,
                                 const RouteEstimationOptions& options) {
  if (!(problem.elapsed_s > 0.0) || !std::isfinite(problem.elapsed_s)) {
    throw Error("route estimation: elapsed time must be positive and finite, got " +
                std::to_string(problem.elapsed_s));
  }
  Search s{problem, travel, options, {}, {}, {}, {}, {}, Clock::now(), false, {}, {}, {}};
  for (std::size_t i = 0; i < problem.desks.size(); ++i) {
    s.elements.push_back(RouteStep::desk(Place::desk(problem.desks[i])));
    s.desk_of.push_back(static_cast<int>(i));
    s.enter_of.push_back(-1);
    s.exit_of.push_back(-1);
  }
  for (std::size_t a = 0; a < problem.frontiers.size(); ++a) {
    if (!problem.frontiers[a].exists) continue;
    for (std::size_t b = 0; b < problem.frontiers.size(); ++b) {
      if (!problem.frontiers[b].exists) continue;
      s.elements.push_back(RouteStep::passage(Place::frontier(problem.frontiers[a]),
                                              Place::frontier(problem.frontiers[b])));
      s.desk_of.push_back(-1);
      s.enter_of.push_back(static_cast<int>(a));
      s.exit_of.push_back(static_cast<int>(b));
    }
  }
  s.desk_used.assign(problem.desks.size(), false);
  s.frontier_used.assign(problem.frontiers.size(), false);
  s.result.elapsed_s = problem.elapsed_s;
  recurse(s);
  std::stable_sort(s.result.candidates.begin(), s.result.candidates.end(),
                   [](const RouteCandidate& x, const RouteCandidate& y) {
                     return x.deviation_s < y.deviation_s;
                   });
  return std::move(s.result);
}

std::optional<ReestimationProblem> reestimation_problem(const RouteCandidate& stored,
                                                        int vanished_frontier_id,
                                                        std::vector<DeskInfo> area_desks,
                                                        std::vector<FrontierInfo> frontiers) {
  for (std::size_t i = 0; i < stored.steps.size(); ++i) {
    const RouteStep& step = stored.steps[i];
    if (!step.is_passage()) continue;
    const bool enter_vanished = step.at.id == vanished_frontier_id;
    const bool exit_vanished = step.exit->id == vanished_frontier_id;
    if (!enter_vanished && !exit_vanished) continue;
    ReestimationProblem r;
    r.passage_index = i;
    // thesis 3.3.1: the vanished frontier is the destination, the recorded stay the elapsed time.
    r.problem.destination = exit_vanished ? *step.exit : step.at;
    r.problem.origin = exit_vanished ? step.at : *step.exit;
    r.problem.elapsed_s = stored.stay_time_s;
    r.problem.desks = std::move(area_desks);
    // The vanished frontier is an end of the route, not a stop on it.
    frontiers.erase(std::remove_if(frontiers.begin(), frontiers.end(),
                                   [&](const FrontierInfo& f) {
                                     return f.id == vanished_frontier_id || !f.exists;
                                   }),
                    frontiers.end());
    r.problem.frontiers = std::move(frontiers);
    return r;
  }
  return std::nullopt;
}

std::optional<EstimationResult> reestimate_after_vanished(const RouteCandidate& stored,
                                                          int vanished_frontier_id,
                                                          std::vector<DeskInfo> area_desks,
                                                          std::vector<FrontierInfo> frontiers,
                                                          const TravelTimeOracle& travel,
                                                          const RouteEstimationOptions& options) {
  auto r = reestimation_problem(stored, vanished_frontier_id, std::move(area_desks),
                                std::move(frontiers));
  if (!r || !(r->problem.elapsed_s > 0.0)) return std::nullopt;
  return estimate_routes(r->problem, travel, options);
}

std::vector<RouteCandidate> splice_reestimation(const RouteCandidate& stored,
                                                const ReestimationProblem& problem,
                                                const EstimationResult& sub,
                                                const TravelTimeOracle& travel) {
  std::vector<RouteCandidate> out;
  if (problem.passage_index >= stored.steps.size()) return out;
  const RouteStep& passage = stored.steps[problem.passage_index];
  if (!passage.is_passage()) return out;
  // The sub-route runs origin -> destination; in visit order it must run entry -> exit.
  const bool reversed = !problem.problem.origin.same_as(passage.at);
  const double elapsed = stored.travel_time_s + stored.stay_time_s;
  const double passage_min_stay = travel.min_stay_s(passage.at, *passage.exit);
  for (const auto& c : sub.candidates) {
    RouteCandidate r;
    r.steps.assign(stored.steps.begin(), stored.steps.begin() + problem.passage_index);
    std::vector<RouteStep> inner = c.steps;
    if (reversed) {
      std::reverse(inner.begin(), inner.end());
      for (auto& st : inner) {
        if (st.is_passage()) std::swap(st.at, *st.exit);
      }
    }
    r.steps.insert(r.steps.end(), inner.begin(), inner.end());
    r.steps.insert(r.steps.end(), stored.steps.begin() + problem.passage_index + 1,
                   stored.steps.end());
    r.travel_time_s = stored.travel_time_s + c.travel_time_s;
    r.min_stay_s = stored.min_stay_s - passage_min_stay + c.min_stay_s;
    r.stay_time_s = r.through_unknown() ? elapsed - r.travel_time_s : 0.0;
    r.deviation_s = std::abs(elapsed - r.travel_time_s);
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace coseek::reasoning
