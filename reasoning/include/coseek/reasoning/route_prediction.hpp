#pragma once
// Prediction of the route the person will take next (thesis 3.3.2).

#include <cstddef>
#include <vector>

#include "coseek/reasoning/places.hpp"
#include "coseek/reasoning/reason.hpp"

namespace coseek::reasoning {

struct RoutePredictionOptions {
  // thesis 3.3.2: the prediction time.
  double horizon_s = 10.0;
  // thesis 3.3.2: extra candidates start at the 2nd, 3rd... nearest desk/frontier while its travel
  // time is within this of the nearest one. "Within" is inclusive: a gap of exactly 3 s branches.
  double branch_window_s = 3.0;
  // thesis 3.3.2: fixed search time added at a desk (s; the thesis gives no value).
  double desk_search_time_s = 5.0;
  // thesis 3.3.2: time spent in the unknown behind a frontier, proportional to its length (s/m;
  // the thesis gives no value).
  double frontier_time_s_per_m = 1.0;
  // Upper bound on the number of candidates (the nearest one included).
  std::size_t max_candidates = 16;
};

struct PredictionCandidate {
  std::vector<Place> stops;       // desks and frontiers in visit order
  std::vector<double> arrival_s;  // time of arrival at each stop, from the start
  double total_time_s = 0.0;      // after the last stop's search / unknown time
  double first_gap_s = 0.0;       // first-leg time minus the nearest first-leg time (s)
};

struct PredictionResult {
  std::vector<PredictionCandidate> candidates;  // [0] starts at the nearest desk/frontier
  double horizon_s = 0.0;                       // horizon used (grown while unseen)
  // Every reachable first stop with its travel time, nearest first: the branching evidence.
  std::vector<Place> first_stops;
  std::vector<double> first_times_s;
  // Why there are this many candidates: the gap of the first start left out (if any) against the
  // branch window.
  Reason reason;
};

// thesis 3.3.2: from `person` (current position, or the last one seen `time_since_seen_s` ago, in
// which case the horizon grows by that time), chain the nearest unsearched desk or existing
// frontier by travel time until the total reaches the horizon. A stop is added while the total
// before it is below the horizon (the person is on the way to it at the horizon).
[[nodiscard]] PredictionResult predict_routes(const Place& person, double time_since_seen_s,
                                              const std::vector<DeskInfo>& desks,
                                              const std::vector<FrontierInfo>& frontiers,
                                              const TravelTimeOracle& travel,
                                              const RoutePredictionOptions& options = {});

// thesis 3.3.2: the first stop of a stored candidate was a frontier that vanished. The new
// candidate starts from the desk or existing frontier nearest (by travel time) to the vanished
// frontier, reached from `person`, and chains from there. Empty result when the stored candidate
// does not start at a vanished frontier or nothing is reachable.
[[nodiscard]] PredictionResult restart_after_vanished(const PredictionCandidate& stored,
                                                      const Place& person, double time_since_seen_s,
                                                      const std::vector<DeskInfo>& desks,
                                                      const std::vector<FrontierInfo>& frontiers,
                                                      const TravelTimeOracle& travel,
                                                      const RoutePredictionOptions& options = {});

}  // namespace coseek::reasoning
