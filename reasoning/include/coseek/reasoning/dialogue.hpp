#pragma once
// Robot-to-person questions and the processing of the person's answers (thesis 4.1, 4.3.2).

#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "coseek/reasoning/reason.hpp"
#include "coseek/reasoning/route_estimation.hpp"
#include "coseek/reasoning/route_prediction.hpp"

namespace coseek::reasoning {

// --- The robot's questions (thesis 4.1.2, Figure 4.1) ---
// "Where did you search?": open question about the estimation candidates.
struct WhereDidYouSearch {};
// "Did you search here?" while pointing at the midpoint of a candidate's stops.
struct DidYouSearchHere {
  std::size_t candidate = 0;  // index into the estimation candidates
  Eigen::Vector2d point_m = Eigen::Vector2d::Zero();
};
// "Where will you search next?": open question about the prediction candidates.
struct WhereWillYouSearchNext {};
using Question = std::variant<WhereDidYouSearch, DidYouSearchHere, WhereWillYouSearchNext>;
[[nodiscard]] const char* text_of(const Question& q);  // the sentence the robot says

// --- The person's answers (thesis 4.3.1, Figure 4.4) ---
struct Yes {};
struct No {};
// "I searched here" with the controller's direction, in the map frame (rad).
struct PointedDirection {
  double yaw_rad = 0.0;
};
using Answer = std::variant<Yes, No, PointedDirection>;
[[nodiscard]] const char* text_of(const Answer& a);

// Which of the two sides an estimation question goes to, from the difference between the second
// smallest and the smallest deviation.
enum class OpenQuestionWhen {
  // thesis 4.1.2 as written: "Where did you search?" when the difference exceeds the threshold.
  kDifferenceAbove,
  // The reverse reading: the open question when the best candidate is not clearly better.
  kDifferenceAtOrBelow,
};
[[nodiscard]] const char* to_string(OpenQuestionWhen w);

struct QuestionOptions {
  // thesis 4.1.2: threshold on (second-best deviation - best deviation), seconds. The thesis
  // speaks of "a certain threshold" without a value.
  double deviation_gap_threshold_s = 2.0;
  OpenQuestionWhen open_question_when = OpenQuestionWhen::kDifferenceAbove;
};

struct QuestionDecision {
  std::optional<Question> question;  // nullopt: no question
  Reason reason;
};

// thesis 4.1.2: the midpoint of a candidate's stops (mean of desk and frontier centres), where the
// robot points when asking "Did you search here?".
[[nodiscard]] Eigen::Vector2d stops_midpoint(const std::vector<Place>& stops);

// thesis 4.1.1, 4.1.2: the question for several estimation candidates (none for 0 or 1).
// `remaining` (indices; all when empty) continues a dialogue after a "No": the question is about
// those candidates only, and indices in the result stay those of `candidates`.
[[nodiscard]] QuestionDecision estimation_question(const std::vector<RouteCandidate>& candidates,
                                                   const QuestionOptions& options = {},
                                                   std::vector<std::size_t> remaining = {});
// thesis 4.1.2: "Where will you search next?" for several prediction candidates.
[[nodiscard]] QuestionDecision prediction_question(
    const std::vector<PredictionCandidate>& candidates);

struct Selection {
  std::vector<std::size_t> remaining;   // indices into the original candidates, still possible
  std::optional<std::size_t> selected;  // set when exactly one candidate is determined
  Reason reason;
};

// thesis 4.3.2: Yes selects the asked candidate, No removes it (the single survivor, if any, is
// then selected); a pointed direction selects the candidate whose direction from the person to
// the midpoint of its stops is closest to the pointed one (angles compared across +-pi).
// `remaining` restricts the choice (all candidates when empty). Misuse (an answer that does not
// fit the question) gives an empty selection with the reason "answer-does-not-fit".
[[nodiscard]] Selection apply_answer(const Question& question, const Answer& answer,
                                     const std::vector<std::vector<Place>>& candidate_stops,
                                     const Eigen::Vector2d& person_m,
                                     std::vector<std::size_t> remaining = {});

[[nodiscard]] std::vector<std::vector<Place>> stops_of(const std::vector<RouteCandidate>& c);
[[nodiscard]] std::vector<std::vector<Place>> stops_of(const std::vector<PredictionCandidate>& c);

// The person's questions to the robot (thesis 4.2, 4.3.3) are in person_questions.hpp.

}  // namespace coseek::reasoning
