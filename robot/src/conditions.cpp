#include "coseek/robot/conditions.hpp"

namespace coseek::robot {

const char* to_string(Condition c) {
  switch (c) {
    case Condition::kNone:
      return "none";
    case Condition::kRobotOnly:
      return "robot_only";
    case Condition::kHumanOnly:
      return "human_only";
    case Condition::kBidirectional:
      return "bidirectional";
    case Condition::kOracle:
      return "oracle";
  }
  return "none";
}

std::optional<Condition> parse_condition(std::string_view name) {
  for (const Condition c : all_conditions()) {
    if (name == to_string(c)) return c;
  }
  return std::nullopt;
}

std::vector<Condition> all_conditions() {
  return {Condition::kNone, Condition::kRobotOnly, Condition::kHumanOnly, Condition::kBidirectional,
          Condition::kOracle};
}

}  // namespace coseek::robot
