#pragma once
// Writing estimation and prediction results into the LabelMap (thesis 4.1.1): a unique result marks
// its desks and the path cells between its stops; several candidates are not written and call for
// a question instead.

#include <cstddef>
#include <vector>

#include "coseek/mapping/label_map.hpp"
#include "coseek/reasoning/fmm_travel_times.hpp"
#include "coseek/reasoning/reason.hpp"
#include "coseek/reasoning/route_estimation.hpp"
#include "coseek/reasoning/route_prediction.hpp"

namespace coseek::reasoning {

struct LabelMapUpdate {
  bool written = false;
  bool ask_question = false;     // thesis 4.1.1: several candidates, the robot asks
  std::size_t desk_cells = 0;    // cells of the candidate's desks newly flagged
  std::size_t path_cells = 0;    // path cells newly flagged
  std::size_t missing_legs = 0;  // legs with no path in the field (left out)
  Reason reason;
};

// thesis 4.1.1 / 3.3.1: with exactly one candidate, flags its desks' cells (desk-id layer) and the
// path origin -> stops -> destination (FMM steepest descent, per leg; a passage through the unknown
// contributes the legs to its entry and from its exit) as kSearchedByPerson.
LabelMapUpdate reflect_estimation(mapping::LabelMap& map, const Place& origin,
                                  const Place& destination,
                                  const std::vector<RouteCandidate>& candidates,
                                  const FmmTravelTimes& travel);

// thesis 4.1.1 / 3.3.2: with exactly one candidate, flags its desks and the path start -> stops as
// kPredictedForPerson.
LabelMapUpdate reflect_prediction(mapping::LabelMap& map, const Place& start,
                                  const std::vector<PredictionCandidate>& candidates,
                                  const FmmTravelTimes& travel);

}  // namespace coseek::reasoning
