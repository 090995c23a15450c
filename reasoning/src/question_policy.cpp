#include "coseek/reasoning/question_policy.hpp"

namespace coseek::reasoning {

namespace {
std::vector<std::size_t> all_indices(std::size_t n) {
  std::vector<std::size_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = i;
  return v;
}

QuestionDecision never(std::size_t n, const char* what) {
  QuestionDecision d;
  d.reason.rule = "policy-never-asks";
  d.reason.thesis_section = "4.1.1";
  d.reason.candidates = all_indices(n);
  d.reason.detail = std::string("never asks; ") + std::to_string(n) + " " + what +
                    " candidate(s) " + (n == 1 ? "written to the map" : "left unresolved");
  return d;
}
}  // namespace

QuestionDecision NeverAskPolicy::on_estimation(const std::vector<RouteCandidate>& c) const {
  return never(c.size(), "estimation");
}

QuestionDecision NeverAskPolicy::on_prediction(const std::vector<PredictionCandidate>& c) const {
  return never(c.size(), "prediction");
}

// thesis 4.1.1: ask whenever there are several candidates.
QuestionDecision ThesisQuestionPolicy::on_estimation(const std::vector<RouteCandidate>& c) const {
  return estimation_question(c, options_);
}

QuestionDecision ThesisQuestionPolicy::on_prediction(
    const std::vector<PredictionCandidate>& c) const {
  return prediction_question(c);
}

std::unique_ptr<QuestionPolicy> make_question_policy(const std::string& name,
                                                     QuestionOptions options) {
  if (name == "never") return std::make_unique<NeverAskPolicy>();
  if (name == "thesis") return std::make_unique<ThesisQuestionPolicy>(options);
  return nullptr;
}

std::vector<std::string> question_policy_names() { return {"never", "thesis"}; }

}  // namespace coseek::reasoning
