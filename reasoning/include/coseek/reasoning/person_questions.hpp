#pragma once
// The person's questions to the robot (thesis 4.2, 4.3.3, 4.4): attention within 7.6 m, "Where
// will you search?", "Where have you searched?" and, while pointing, "Have you searched there?".

#include <optional>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/pointing.hpp"
#include "coseek/reasoning/reason.hpp"

namespace coseek::reasoning {

struct PersonQuestionOptions {
  // thesis 4.2: the outer bound of public distance; attention is accepted within it (inclusive).
  double attention_range_m = 7.6;
  // thesis 4.4.1: 20 degrees either side of a viewpoint's bearing.
  geometry::PointingOptions pointing;
  // thesis 4.4.2: clusters of up to 3 nearby searched desks.
  geometry::DeskClusterOptions clusters;
};

// What the robot knows of its own search (thesis 4.4.1: every reached viewpoint is recorded).
struct RobotSearchHistory {
  std::vector<geometry::Viewpoint> viewpoints;  // in the order reached
  // Outlines of the desks the robot searched and their ids (same order), for the clusters.
  std::vector<geometry::Polygon2> searched_desks;
  std::vector<int> searched_desk_ids;
  // The next viewpoint the action planner chose (thesis 4.3.3 "based on its action planning").
  std::optional<Eigen::Vector2d> next_viewpoint;
};

struct WhereWillYouSearch {};
struct WhereHaveYouSearched {};
struct HaveYouSearchedThere {
  double pointing_yaw_rad = 0.0;  // world frame, from the person's position
};
using PersonQuestion = std::variant<WhereWillYouSearch, WhereHaveYouSearched, HaveYouSearchedThere>;
// The sentence the person says: "Where will you search?", "Where have you searched?", "Have you
// searched there?".
[[nodiscard]] const char* text_of(const PersonQuestion& q);

struct RobotAnswer {
  enum class Kind {
    kNoAttention,  // the person is beyond the attention range: the robot does not respond
    kPoint,        // the robot points at `target`
    kCannotPoint,  // nothing to point at (no plan, no history)
    kYes,          // "Yes, I have searched there"
    kNo,           // "No, I have not searched there"
  };
  Kind kind = Kind::kNoAttention;
  double face_yaw_rad = 0.0;              // the robot turns to face the person (thesis 4.3.3)
  std::optional<Eigen::Vector2d> target;  // pointed at, or the matched viewpoint
  std::optional<std::size_t> viewpoint;   // index of the matched viewpoint
  std::vector<int> cluster_desk_ids;      // the matched desk cluster's desks
  Reason reason;
};

[[nodiscard]] const char* to_string(RobotAnswer::Kind k);  // "no-attention", "point", ...

// thesis 4.2: attention is accepted when the person is within attention_range_m of the robot.
[[nodiscard]] bool attention_accepted(const Eigen::Vector2d& robot, const Eigen::Vector2d& person,
                                      const PersonQuestionOptions& options = {});

// thesis 4.3.3 / 4.4: the robot's answer. "Have you searched there?" first matches the recorded
// viewpoints (desk viewpoints first, frontier viewpoints only without any desk viewpoint, within
// the pointing margin, geometry::match_pointing); otherwise a cluster of up to 3 searched desks
// whose hull's angular extent from the person contains the direction (geometry::pointing_hits).
[[nodiscard]] RobotAnswer answer_person(const Eigen::Vector2d& robot, const Eigen::Vector2d& person,
                                        const PersonQuestion& question,
                                        const RobotSearchHistory& history,
                                        const PersonQuestionOptions& options = {});

}  // namespace coseek::reasoning
