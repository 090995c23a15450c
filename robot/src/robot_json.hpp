#pragma once
// The robot's events.jsonl fields shared by its source files (private header).

#include <nlohmann/json.hpp>

#include "coseek/reasoning/reason.hpp"

namespace coseek::robot {

// A reasoning::Reason as an event's "reason" object: rule, thesis section, detail, and the
// candidates, value and threshold where the rule has them. Decisions leave out the candidates
// (every frontier and desk the planner looked at: the event names the one it chose).
[[nodiscard]] inline nlohmann::json reason_json(const reasoning::Reason& r,
                                                bool with_candidates = true) {
  nlohmann::json j = {{"rule", r.rule}, {"thesis", r.thesis_section}, {"detail", r.detail}};
  if (with_candidates && !r.candidates.empty()) j["candidates"] = r.candidates;
  if (r.value) j["value"] = *r.value;
  if (r.threshold) j["threshold"] = *r.threshold;
  return j;
}

}  // namespace coseek::robot
