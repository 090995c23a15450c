#pragma once
// The communication conditions of the experiment (thesis 5.2) and the oracle bound.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace coseek::robot {

enum class Condition {
  kNone,           // no dialogue
  kRobotOnly,      // only the robot asks (thesis "Robot-Only Questioning")
  kHumanOnly,      // only the person asks
  kBidirectional,  // both may ask
  kOracle,         // no dialogue; the robot knows the person's true past and next desks for free
};

[[nodiscard]] const char* to_string(Condition c);  // "none", "robot_only", ...
[[nodiscard]] std::optional<Condition> parse_condition(std::string_view name);
// The four conditions of the thesis, then the oracle.
[[nodiscard]] std::vector<Condition> all_conditions();
[[nodiscard]] inline bool robot_may_ask(Condition c) {
  return c == Condition::kRobotOnly || c == Condition::kBidirectional;
}
[[nodiscard]] inline bool person_may_ask(Condition c) {
  return c == Condition::kHumanOnly || c == Condition::kBidirectional;
}

}  // namespace coseek::robot
