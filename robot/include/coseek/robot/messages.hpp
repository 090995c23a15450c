#pragma once
// What the robot says in a dialogue with the person (thesis 4.3): its questions, with the
// interval they are about, and its replies to the person's questions, with where it points.

#include <vector>

#include <Eigen/Core>

#include "coseek/reasoning/dialogue.hpp"
#include "coseek/reasoning/person_questions.hpp"

namespace coseek::robot {

// The robot's question, with the interval it asks about (estimation questions: between the two
// observations of the person the candidates connect).
struct RobotQuestion {
  reasoning::Question question;
  double about_from_s = 0.0;
  double about_to_s = 0.0;
};

// The robot's reply to a person's question, with where it points, for the person to interpret
// (the robot's desk ids mean nothing to the person; positions do).
struct RobotReply {
  reasoning::RobotAnswer answer;
  std::vector<Eigen::Vector2d> indicated_points_m;  // pointed target, cluster desk centres
};

}  // namespace coseek::robot
