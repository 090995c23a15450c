#include "coseek/reasoning/route_estimation.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "coseek/core/error.hpp"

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

// Everything the recursion shares. Places are indexed: 0 = origin, then desks, then frontiers;
// travel times between them are looked up once, so a visit order costs O(1) oracle work.
struct Element {
  RouteStep step;
  int desk = -1;              // desk index, or -1 for a passage
  int enter = -1, exit = -1;  // frontier indices of a passage
  std::size_t start = 0;      // place index where the step begins
  std::size_t end = 0;        // place index where it ends (the exit frontier of a passage)
  double dwell_s = 0.0;       // desk search time
  double min_stay_s = 0.0;    // thesis 3.3.1: minimum stay of a passage
};

struct Search {
  Search(const EstimationProblem& p, const TravelTimeOracle& t, const RouteEstimationOptions& o)
      : problem(p), travel(t), options(o) {}
  const EstimationProblem& problem;
  const TravelTimeOracle& travel;
  const RouteEstimationOptions& options;
  std::vector<Element> elements;           // desks, then passages (enter, exit)
  std::vector<std::vector<double>> leg_s;  // [from place][to place]
  std::vector<double> to_destination_s;    // [from place]
  EstimationResult result;
  Clock::time_point start = Clock::now();
  bool stop = false;
  // Each desk and each frontier at most once on a route.
  std::vector<bool> desk_used, frontier_used;
  std::vector<RouteStep> current;
  std::array<std::size_t, 5> outcomes{};  // per StepOutcome
};

// Travel so far from the origin to the end of the last step, desk search times included.
struct Prefix {
  double travel_s = 0.0;
  double min_stay_s = 0.0;
  bool through_unknown = false;
  std::size_t at = 0;
};

struct Evaluation {
  double travel_s = 0.0;
  double min_stay_s = 0.0;
  bool through_unknown = false;
};

void record(Search& s, const Evaluation& e, StepOutcome outcome) {
  ++s.outcomes[static_cast<std::size_t>(outcome)];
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

// Judges s.current as a complete route; returns whether longer visit orders through it are to
// be examined.
bool examine_order(Search& s, const Evaluation& e) {
  ++s.result.nodes_visited;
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

void recurse(Search& s, const Prefix& pre) {
  if (out_of_budget(s)) return;
  const Evaluation e{pre.travel_s + s.to_destination_s[pre.at], pre.min_stay_s,
                     pre.through_unknown};
  const bool extend = examine_order(s, e);
  // The root (the direct route) is always expanded: the halting and pruning rules apply to
  // combinations of desks and frontiers.
  if (!extend && !s.current.empty()) return;
  for (const Element& el : s.elements) {
    if (s.stop) return;
    if (el.desk >= 0 ? static_cast<bool>(s.desk_used[el.desk])
                     : s.frontier_used[el.enter] || s.frontier_used[el.exit])
      continue;
    Prefix next;
    next.travel_s = pre.travel_s + s.leg_s[pre.at][el.start];
    if (el.desk >= 0) {
      next.travel_s += el.dwell_s;
      next.min_stay_s = pre.min_stay_s;
      next.through_unknown = pre.through_unknown;
      s.desk_used[el.desk] = true;
    } else {
      // thesis 3.3.1: inside the unknown only a minimum stay is known.
      next.min_stay_s = pre.min_stay_s + el.min_stay_s;
      next.through_unknown = true;
      s.frontier_used[el.enter] = s.frontier_used[el.exit] = true;
    }
    next.at = el.end;
    s.current.push_back(el.step);
    recurse(s, next);
    s.current.pop_back();
    if (el.desk >= 0) {
      s.desk_used[el.desk] = false;
    } else {
      s.frontier_used[el.enter] = s.frontier_used[el.exit] = false;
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
  Search s(problem, travel, options);
  const std::size_t nd = problem.desks.size(), nf = problem.frontiers.size();
  std::vector<Place> places{problem.origin};
  for (const auto& d : problem.desks) places.push_back(Place::desk(d));
  for (const auto& f : problem.frontiers) places.push_back(Place::frontier(f));
  s.leg_s.assign(places.size(), std::vector<double>(places.size(), kUnreachable));
  s.to_destination_s.resize(places.size());
  for (std::size_t i = 0; i < places.size(); ++i) {
    s.to_destination_s[i] = travel.time_s(places[i], problem.destination);
    for (std::size_t j = 1; j < places.size(); ++j)
      s.leg_s[i][j] = travel.time_s(places[i], places[j]);
  }
  for (std::size_t i = 0; i < nd; ++i) {
    Element el;
    el.step = RouteStep::desk(places[1 + i]);
    el.desk = static_cast<int>(i);
    el.start = el.end = 1 + i;
    el.dwell_s = options.desk_search_time_s;
    s.elements.push_back(el);
  }
  for (std::size_t a = 0; a < nf; ++a) {
    if (!problem.frontiers[a].exists) continue;
    for (std::size_t b = 0; b < nf; ++b) {
      if (!problem.frontiers[b].exists) continue;
      Element el;
      el.start = 1 + nd + a;
      el.end = 1 + nd + b;
      el.step = RouteStep::passage(places[el.start], places[el.end]);
      el.enter = static_cast<int>(a);
      el.exit = static_cast<int>(b);
      // Only compared with the elapsed time (a trace records the exact values).
      el.min_stay_s =
          options.record_trace
              ? travel.min_stay_s(places[el.start], places[el.end])
              : travel.min_stay_within_s(places[el.start], places[el.end], problem.elapsed_s);
      s.elements.push_back(el);
    }
  }
  s.desk_used.assign(nd, false);
  s.frontier_used.assign(nf, false);
  s.result.elapsed_s = problem.elapsed_s;
  recurse(s, Prefix{});
  std::stable_sort(s.result.candidates.begin(), s.result.candidates.end(),
                   [](const RouteCandidate& x, const RouteCandidate& y) {
                     return x.deviation_s < y.deviation_s;
                   });
  Reason& why = s.result.reason;
  why.rule = "route-estimation";
  why.thesis_section = "3.3.1";
  for (std::size_t i = 0; i < s.result.candidates.size(); ++i) why.candidates.push_back(i);
  why.threshold = options.desk_match_fraction * problem.elapsed_s;
  const auto& n = s.outcomes;
  why.detail = std::to_string(s.result.nodes_visited) + " visit orders: " + std::to_string(n[0]) +
               " candidates, " + std::to_string(n[1]) + " over the time limit, " +
               std::to_string(n[2]) + " short of a minimum stay, " + std::to_string(n[3]) +
               " unreachable, " + std::to_string(n[4]) +
               " extended; cut: " + to_string(s.result.cut);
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
