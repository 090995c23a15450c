#pragma once
// When the robot asks the person (thesis 4.1.1), behind one interface so that experiments can
// compare policies. Every policy passes the contract suite in tests/reasoning.

#include <memory>
#include <string>
#include <vector>

#include "coseek/reasoning/dialogue.hpp"

namespace coseek::reasoning {

class QuestionPolicy {
 public:
  virtual ~QuestionPolicy() = default;
  [[nodiscard]] virtual std::string name() const = 0;
  [[nodiscard]] virtual QuestionDecision on_estimation(
      const std::vector<RouteCandidate>& candidates) const = 0;
  [[nodiscard]] virtual QuestionDecision on_prediction(
      const std::vector<PredictionCandidate>& candidates) const = 0;
};

// Never asks: several candidates stay unresolved (none is written into the LabelMap).
class NeverAskPolicy final : public QuestionPolicy {
 public:
  [[nodiscard]] std::string name() const override { return "never"; }
  [[nodiscard]] QuestionDecision on_estimation(
      const std::vector<RouteCandidate>& candidates) const override;
  [[nodiscard]] QuestionDecision on_prediction(
      const std::vector<PredictionCandidate>& candidates) const override;
};

// thesis 4.1.1: asks whenever there are several candidates, with the questions of 4.1.2.
class ThesisQuestionPolicy final : public QuestionPolicy {
 public:
  explicit ThesisQuestionPolicy(QuestionOptions options = {}) : options_(options) {}
  [[nodiscard]] std::string name() const override { return "thesis"; }
  [[nodiscard]] QuestionDecision on_estimation(
      const std::vector<RouteCandidate>& candidates) const override;
  [[nodiscard]] QuestionDecision on_prediction(
      const std::vector<PredictionCandidate>& candidates) const override;

 private:
  QuestionOptions options_;
};

// "never" or "thesis"; nullptr for an unknown name.
[[nodiscard]] std::unique_ptr<QuestionPolicy> make_question_policy(const std::string& name,
                                                                   QuestionOptions options = {});
[[nodiscard]] std::vector<std::string> question_policy_names();

}  // namespace coseek::reasoning
