#pragma once
// Estimation of the route the person took between two observations (thesis 3.3.1).

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "coseek/reasoning/places.hpp"
#include "coseek/reasoning/reason.hpp"

namespace coseek::reasoning {

// One element of a visit order: a desk, or a passage through the unknown that leaves the known
// map at one frontier and comes back at another (or the same) frontier.
struct RouteStep {
  Place at;                   // the desk, or the frontier where the person entered the unknown
  std::optional<Place> exit;  // set for a passage: the frontier where the person came back

  [[nodiscard]] bool is_passage() const { return exit.has_value(); }
  [[nodiscard]] static RouteStep desk(const Place& d) { return {d, std::nullopt}; }
  [[nodiscard]] static RouteStep passage(const Place& enter, const Place& leave) {
    return {enter, leave};
  }
};

struct RouteCandidate {
  std::vector<RouteStep> steps;  // in visit order
  // Known-space travel from the origin through the steps to the destination plus one desk search
  // time per desk (s). A passage contributes the legs to and from its frontiers, not its inside.
  double travel_time_s = 0.0;
  // elapsed - travel_time for a route through the unknown (the time spent there); 0 for desk-only.
  double stay_time_s = 0.0;
  // thesis 3.3.1: the least time the passages need (sum of the minimum stays); 0 for desk-only.
  double min_stay_s = 0.0;
  // |elapsed - travel_time| (s): the thesis's "deviation" used to rank candidates (4.1.2).
  double deviation_s = 0.0;

  [[nodiscard]] bool through_unknown() const;
  // Desks and frontiers in visit order (a passage gives its entry and, if different, its exit).
  [[nodiscard]] std::vector<Place> stops() const;
};

struct RouteEstimationOptions {
  // Time the person spends searching one desk, added per desk on a route (s). The thesis uses a
  // fixed search time without giving its value.
  double desk_search_time_s = 5.0;
  // thesis 3.3.1: a desk-only route is a candidate when |T - elapsed| < this x elapsed.
  double desk_match_fraction = 0.2;
  // thesis 3.3.1: a visit order is pruned when T > (1 + this) x elapsed.
  double overrun_fraction = 0.2;
  // Enumeration bounds. The node count is the primary, deterministic cut; the wall-clock bound
  // (0 = off) is a safety net only, since where it cuts depends on the machine.
  std::size_t max_nodes = 200000;
  double max_wall_time_s = 0.0;
  std::size_t max_candidates = 10000;
  // Consider the direct route (no desk, no frontier) as a candidate. The root is always expanded.
  bool direct_route_is_candidate = true;
  // Keep every visit order examined, with its outcome (tests, explanations).
  bool record_trace = false;
};

struct EstimationProblem {
  Place origin;       // previous observed position (or a frontier when re-estimating)
  Place destination;  // current observed position (or the vanished frontier)
  double elapsed_s = 0.0;
  std::vector<DeskInfo> desks;          // desks the route may visit
  std::vector<FrontierInfo> frontiers;  // only those that still exist are used
};

enum class StepOutcome {
  kCandidate,      // recorded, not extended (thesis 3.3.1 "the search is halted")
  kPrunedOverrun,  // T > (1 + overrun) x elapsed
  kPrunedStay,     // through a frontier with stay < minimum stay
  kUnreachable,    // a leg has no path
  kExtended,       // neither: longer visit orders through it are examined
};
[[nodiscard]] const char* to_string(StepOutcome o);

struct TraceEntry {
  std::vector<RouteStep> steps;
  double travel_time_s = 0.0;
  double stay_time_s = 0.0;
  double min_stay_s = 0.0;
  StepOutcome outcome = StepOutcome::kExtended;
};

enum class EnumerationCut { kNone, kNodeLimit, kTimeLimit, kCandidateLimit };
[[nodiscard]] const char* to_string(EnumerationCut c);

struct EstimationResult {
  // Sorted by deviation, ties by enumeration order.
  std::vector<RouteCandidate> candidates;
  std::size_t nodes_visited = 0;  // visit orders examined (the root, the empty order, included)
  EnumerationCut cut = EnumerationCut::kNone;
  double elapsed_s = 0.0;
  std::vector<TraceEntry> trace;  // in examination order, when options.record_trace
  // Summary: how many visit orders were judged and how, the desk-match tolerance (s) as threshold.
  Reason reason;
};

// thesis 3.3.1: recursive enumeration of visit orders of desks and frontier passages from
// problem.origin to problem.destination. Deterministic: desks are tried in the given order, then
// passages (entry frontier, exit frontier) in the given frontier order.
[[nodiscard]] EstimationResult estimate_routes(const EstimationProblem& problem,
                                               const TravelTimeOracle& travel,
                                               const RouteEstimationOptions& options = {});

// thesis 3.3.1: a frontier on a stored candidate vanished because the map grew. Estimates the
// passage again inside the newly known area: the recorded stay time is the elapsed time, the
// vanished frontier the destination, and the origin the passage's other frontier (the vanished one
// itself when the person left and came back there). `area_desks` are the desks of the new area,
// `frontiers` the current ones. nullopt when the candidate has no passage through that frontier.
struct ReestimationProblem {
  EstimationProblem problem;  // as built from the stored candidate
  std::size_t passage_index = 0;
};
[[nodiscard]] std::optional<ReestimationProblem> reestimation_problem(
    const RouteCandidate& stored, int vanished_frontier_id, std::vector<DeskInfo> area_desks,
    std::vector<FrontierInfo> frontiers);
[[nodiscard]] std::optional<EstimationResult> reestimate_after_vanished(
    const RouteCandidate& stored, int vanished_frontier_id, std::vector<DeskInfo> area_desks,
    std::vector<FrontierInfo> frontiers, const TravelTimeOracle& travel,
    const RouteEstimationOptions& options = {});

// The stored candidate with its passage replaced by each re-estimated sub-route (reversed when the
// vanished frontier was the passage's entry): travel time = stored + sub-route, stay and minimum
// stay from the sub-route and the remaining passages, deviation against the original elapsed time.
[[nodiscard]] std::vector<RouteCandidate> splice_reestimation(const RouteCandidate& stored,
                                                              const ReestimationProblem& problem,
                                                              const EstimationResult& sub,
                                                              const TravelTimeOracle& travel);

}  // namespace coseek::reasoning
