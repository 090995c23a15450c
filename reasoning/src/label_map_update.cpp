#include "coseek/reasoning/label_map_update.hpp"

namespace coseek::reasoning {

namespace {

std::size_t count_flag(const mapping::LabelMap& map, std::uint8_t flag) { return map.count(flag); }

// Flags the desks among `stops` and the legs between consecutive places of `route`.
LabelMapUpdate write(mapping::LabelMap& map, const std::vector<Place>& stops,
                     const std::vector<std::pair<Place, Place>>& legs, const FmmTravelTimes& travel,
                     std::uint8_t flag) {
  LabelMapUpdate u;
  const std::size_t before_all = count_flag(map, flag);
  const auto& ids = map.desk_ids();
  for (const Place& s : stops) {
    if (s.kind != Place::Kind::kDesk) continue;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (ids[i] != 0 && static_cast<int>(ids[i]) == s.id) {
        map.add_coverage(map.grid().cell_at(i), flag);
      }
    }
  }
  const std::size_t after_desks = count_flag(map, flag);
  u.desk_cells = after_desks - before_all;
  for (const auto& [a, b] : legs) {
    const auto path = travel.path(a, b);
    if (!path) {
      ++u.missing_legs;
      continue;
    }
    map.mark_path(*path, flag);
  }
  u.path_cells = count_flag(map, flag) - after_desks;
  u.written = true;
  return u;
}

LabelMapUpdate not_written(std::size_t n, const char* section, const char* what) {
  LabelMapUpdate u;
  u.ask_question = n > 1;
  std::vector<std::size_t> all(n);
  for (std::size_t i = 0; i < n; ++i) all[i] = i;
  u.reason = {n > 1 ? "several-candidates-ask" : "no-candidate",
              section,
              n > 1
                  ? std::string("several ") + what + " candidates: nothing written, the robot asks"
                  : std::string("no ") + what + " candidate: nothing written",
              all,
              static_cast<double>(n),
              1.0};
  return u;
}

}  // namespace

LabelMapUpdate reflect_estimation(mapping::LabelMap& map, const Place& origin,
                                  const Place& destination,
                                  const std::vector<RouteCandidate>& candidates,
                                  const FmmTravelTimes& travel) {
  // thesis 4.1.1: only a unique result is written; several call for a question.
  if (candidates.size() != 1) return not_written(candidates.size(), "4.1.1", "estimation");
  const RouteCandidate& c = candidates[0];
  std::vector<std::pair<Place, Place>> legs;
  Place at = origin;
  for (const RouteStep& s : c.steps) {
    legs.emplace_back(at, s.at);
    at = s.is_passage() ? *s.exit : s.at;  // the inside of a passage is unknown: no path there
  }
  legs.emplace_back(at, destination);
  LabelMapUpdate u = write(map, c.stops(), legs, travel, mapping::kSearchedByPerson);
  u.reason = {"unique-estimation-written",
              "4.1.1",
              "one estimation candidate: its desks and path are marked searched by the person",
              {0},
              1.0,
              1.0};
  return u;
}

LabelMapUpdate reflect_prediction(mapping::LabelMap& map, const Place& start,
                                  const std::vector<PredictionCandidate>& candidates,
                                  const FmmTravelTimes& travel) {
  if (candidates.size() != 1) return not_written(candidates.size(), "4.1.1", "prediction");
  const PredictionCandidate& c = candidates[0];
  std::vector<std::pair<Place, Place>> legs;
  Place at = start;
  for (const Place& s : c.stops) {
    legs.emplace_back(at, s);
    at = s;
  }
  LabelMapUpdate u = write(map, c.stops, legs, travel, mapping::kPredictedForPerson);
  u.reason = {"unique-prediction-written",
              "4.1.1",
              "one prediction candidate: its desks and path are marked predicted for the person",
              {0},
              1.0,
              1.0};
  return u;
}

}  // namespace coseek::reasoning
