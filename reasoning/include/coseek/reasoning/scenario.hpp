#pragma once
// A reasoning scenario: desks, frontiers, travel times and timed observations of the person, read
// from a YAML file (format in docs/reasoning.md), and the library's answers to it as JSON.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coseek/reasoning/dialogue.hpp"
#include "coseek/reasoning/person_questions.hpp"
#include "coseek/reasoning/places.hpp"
#include "coseek/reasoning/route_estimation.hpp"
#include "coseek/reasoning/route_prediction.hpp"

namespace coseek::reasoning {

struct Observation {
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  double time_s = 0.0;
};

struct TimedPair {
  Place a, b;
  double seconds = 0.0;
};

struct Scenario {
  std::string source;  // file it was read from
  std::vector<DeskInfo> desks;
  std::vector<FrontierInfo> frontiers;
  // Straight-line travel at this speed for every pair the tables do not list.
  double walking_speed_mps = 1.0;
  std::vector<TimedPair> travel_times;
  std::vector<TimedPair> min_stays;
  // Observations of the person, oldest first; observation i is Place::point(i, ...).
  std::vector<Observation> observations;
  // Time now; the person was last seen at the last observation (default: now is that time).
  std::optional<double> now_s;
  RouteEstimationOptions estimation;
  RoutePredictionOptions prediction;
  QuestionOptions question;
  std::string policy = "thesis";
  std::optional<Answer> answer;  // the person's answer to the question the robot asks
  // The robot's side (thesis 4.2-4.4): its position and search history, and a question the
  // person asks it (from the last observed position).
  Eigen::Vector2d robot_m = Eigen::Vector2d::Zero();
  RobotSearchHistory robot_history;
  std::optional<PersonQuestion> person_question;
  PersonQuestionOptions person_question_options;
};

// Reads and validates a scenario; throws coseek::Error "FILE:LINE:COLUMN: message" on bad input.
[[nodiscard]] Scenario load_scenario(const std::string& path);
// Parses scenario text (`source` names it in errors).
[[nodiscard]] Scenario parse_scenario(const std::string& text, const std::string& source);

// Runs estimation (between the last two observations), prediction (from the last one), the
// policy's question and the answer's selection; returns pretty JSON (deterministic).
[[nodiscard]] std::string reason_about(const Scenario& scenario);

}  // namespace coseek::reasoning
