#include "coseek/reasoning/route_prediction.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "coseek/core/error.hpp"

namespace coseek::reasoning {

namespace {

struct Target {
  Place place;
  double dwell_s = 0.0;  // desk search time or time in the unknown behind a frontier
};

// thesis 3.3.2: the person searches unexplored desks and frontiers.
std::vector<Target> targets_of(const std::vector<DeskInfo>& desks,
                               const std::vector<FrontierInfo>& frontiers,
                               const RoutePredictionOptions& o) {
  std::vector<Target> t;
  for (const auto& d : desks) {
    if (!d.searched) t.push_back({Place::desk(d), o.desk_search_time_s});
  }
  for (const auto& f : frontiers) {
    // thesis 3.3.2: for a frontier, time proportional to its length in the unknown.
    if (f.exists) t.push_back({Place::frontier(f), o.frontier_time_s_per_m * f.length_m});
  }
  return t;
}

struct Ranked {
  std::size_t target;
  double time_s;
};

// Reachable targets not yet used, nearest first; ties by kind then id (deterministic).
std::vector<Ranked> ranked_from(const Place& from, const std::vector<Target>& targets,
                                const std::vector<bool>& used, const TravelTimeOracle& travel) {
  std::vector<Ranked> r;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    if (used[i] || targets[i].place.same_as(from)) continue;
    const double t = travel.time_s(from, targets[i].place);
    if (std::isfinite(t)) r.push_back({i, t});
  }
  std::sort(r.begin(), r.end(), [&](const Ranked& a, const Ranked& b) {
    if (a.time_s != b.time_s) return a.time_s < b.time_s;
    return targets[a.target].place.key() < targets[b.target].place.key();
  });
  return r;
}

// thesis 3.3.2 steps 1-5: go to `first` (reached after first_time_s), then always to the nearest
// remaining target, while the total is below the horizon.
PredictionCandidate chain(std::size_t first, double first_time_s,
                          const std::vector<Target>& targets, double horizon_s,
                          const TravelTimeOracle& travel) {
  PredictionCandidate c;
  std::vector<bool> used(targets.size(), false);
  std::size_t at = first;
  double total = first_time_s;
  while (true) {
    used[at] = true;
    c.stops.push_back(targets[at].place);
    c.arrival_s.push_back(total);
    total += targets[at].dwell_s;
    if (total >= horizon_s) break;
    const auto next = ranked_from(targets[at].place, targets, used, travel);
    if (next.empty()) break;
    at = next.front().target;
    total += next.front().time_s;
  }
  c.total_time_s = total;
  return c;
}

std::string seconds(double v) {
  std::ostringstream o;
  o << v << " s";
  return o.str();
}

double grown_horizon(double time_since_seen_s, const RoutePredictionOptions& o) {
  if (!(time_since_seen_s >= 0.0) || !std::isfinite(time_since_seen_s)) {
    throw Error("route prediction: time since the person was seen must be >= 0, got " +
                std::to_string(time_since_seen_s));
  }
  // thesis 3.3.2: while unseen, the prediction time grows by the time since last seen.
  return o.horizon_s + time_since_seen_s;
}

}  // namespace

PredictionResult predict_routes(const Place& person, double time_since_seen_s,
                                const std::vector<DeskInfo>& desks,
                                const std::vector<FrontierInfo>& frontiers,
                                const TravelTimeOracle& travel,
                                const RoutePredictionOptions& options) {
  PredictionResult result;
  result.horizon_s = grown_horizon(time_since_seen_s, options);
  const auto targets = targets_of(desks, frontiers, options);
  const auto first = ranked_from(person, targets, std::vector<bool>(targets.size(), false), travel);
  for (const auto& r : first) {
    result.first_stops.push_back(targets[r.target].place);
    result.first_times_s.push_back(r.time_s);
  }
  Reason& why = result.reason;
  why.rule = "branch-within-window";
  why.thesis_section = "3.3.2";
  why.threshold = options.branch_window_s;
  for (std::size_t k = 0; k < first.size(); ++k) {
    const double gap = first[k].time_s - first.front().time_s;
    // thesis 3.3.2: extra candidates while the gap to the nearest is within 3 s (inclusive);
    // generation stops at the first one beyond.
    if (k > 0 && gap > options.branch_window_s) {
      why.value = gap;
      break;
    }
    if (k >= options.max_candidates) {
      why.rule = "candidate-limit";
      break;
    }
    auto c = chain(first[k].target, first[k].time_s, targets, result.horizon_s, travel);
    c.first_gap_s = gap;
    result.candidates.push_back(std::move(c));
    why.candidates.push_back(k);
  }
  why.detail = first.empty() ? "no reachable desk or frontier"
                             : std::to_string(result.candidates.size()) +
                                   " candidate(s) starting within the branch window of the "
                                   "nearest first stop; horizon " +
                                   seconds(result.horizon_s);
  return result;
}

PredictionResult restart_after_vanished(const PredictionCandidate& stored, const Place& person,
                                        double time_since_seen_s,
                                        const std::vector<DeskInfo>& desks,
                                        const std::vector<FrontierInfo>& frontiers,
                                        const TravelTimeOracle& travel,
                                        const RoutePredictionOptions& options) {
  PredictionResult result;
  result.horizon_s = grown_horizon(time_since_seen_s, options);
  if (stored.stops.empty() || stored.stops.front().kind != Place::Kind::kFrontier) return result;
  const Place& vanished = stored.stops.front();
  const bool still_there = std::any_of(frontiers.begin(), frontiers.end(), [&](const auto& f) {
    return f.id == vanished.id && f.exists;
  });
  if (still_there) return result;
  const auto targets = targets_of(desks, frontiers, options);
  // thesis 3.3.2: the desk/frontier nearest to the vanished frontier becomes the starting point.
  const auto near =
      ranked_from(vanished, targets, std::vector<bool>(targets.size(), false), travel);
  result.reason.rule = "restart-after-vanished-frontier";
  result.reason.thesis_section = "3.3.2";
  result.reason.detail = "frontier " + std::to_string(vanished.id) +
                         " vanished; restart at the desk or frontier nearest to it";
  for (const auto& n : near) {
    const double t = travel.time_s(person, targets[n.target].place);
    if (!std::isfinite(t)) continue;
    result.first_stops.push_back(targets[n.target].place);
    result.first_times_s.push_back(t);
    result.candidates.push_back(chain(n.target, t, targets, result.horizon_s, travel));
    result.reason.candidates = {0};
    break;
  }
  return result;
}

}  // namespace coseek::reasoning
