#include "coseek/reasoning/dialogue.hpp"

#include <algorithm>
#include <cmath>

#include "coseek/geometry/pose.hpp"

namespace coseek::reasoning {

namespace {
template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

std::vector<std::size_t> all_indices(std::size_t n) {
  std::vector<std::size_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = i;
  return v;
}
}  // namespace

const char* text_of(const Question& q) {
  return std::visit(
      Overloaded{[](const WhereDidYouSearch&) { return "Where did you search?"; },
                 [](const DidYouSearchHere&) { return "Did you search here?"; },
                 [](const WhereWillYouSearchNext&) { return "Where will you search next?"; }},
      q);
}

const char* text_of(const Answer& a) {
  return std::visit(Overloaded{[](const Yes&) { return "Yes"; }, [](const No&) { return "No"; },
                               [](const PointedDirection&) { return "I searched here"; }},
                    a);
}

const char* to_string(OpenQuestionWhen w) {
  return w == OpenQuestionWhen::kDifferenceAbove ? "difference-above" : "difference-at-or-below";
}

Eigen::Vector2d stops_midpoint(const std::vector<Place>& stops) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (const auto& p : stops) sum += p.position_m;
  return stops.empty() ? sum : Eigen::Vector2d(sum / static_cast<double>(stops.size()));
}

std::vector<std::vector<Place>> stops_of(const std::vector<RouteCandidate>& c) {
  std::vector<std::vector<Place>> out;
  for (const auto& r : c) out.push_back(r.stops());
  return out;
}

std::vector<std::vector<Place>> stops_of(const std::vector<PredictionCandidate>& c) {
  std::vector<std::vector<Place>> out;
  for (const auto& r : c) out.push_back(r.stops);
  return out;
}

QuestionDecision estimation_question(const std::vector<RouteCandidate>& candidates,
                                     const QuestionOptions& options,
                                     std::vector<std::size_t> remaining) {
  QuestionDecision d;
  d.reason.thesis_section = "4.1.1";
  if (remaining.empty()) remaining = all_indices(candidates.size());
  remaining.erase(std::remove_if(remaining.begin(), remaining.end(),
                                 [&](std::size_t i) { return i >= candidates.size(); }),
                  remaining.end());
  if (remaining.size() < 2) {
    d.reason.rule = remaining.empty() ? "no-candidate" : "unique-candidate";
    d.reason.detail = remaining.empty() ? "no estimation candidate: nothing to ask"
                                        : "one estimation candidate: it is written to the map";
    d.reason.candidates = remaining;
    return d;
  }
  // thesis 4.1.2: compare the deviation closest to the elapsed time with the second closest.
  std::vector<std::size_t> order = remaining;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return candidates[a].deviation_s < candidates[b].deviation_s;
  });
  const std::size_t best = order[0], second = order[1];
  const double gap = candidates[second].deviation_s - candidates[best].deviation_s;
  const bool above = gap > options.deviation_gap_threshold_s;
  const bool open =
      options.open_question_when == OpenQuestionWhen::kDifferenceAbove ? above : !above;
  d.reason.thesis_section = "4.1.2";
  d.reason.candidates = {best, second};
  d.reason.value = gap;
  d.reason.threshold = options.deviation_gap_threshold_s;
  const std::string cmp = std::string(above ? "above" : "at or below") + " the threshold (" +
                          to_string(options.open_question_when) + ")";
  if (open) {
    d.question = WhereDidYouSearch{};
    d.reason.rule = "open-question";
    d.reason.detail = "deviation gap between best and second-best candidate is " + cmp +
                      ": ask where the person searched";
  } else {
    // thesis 4.1.2: point at the middle of the best candidate's desks and frontiers.
    d.question = DidYouSearchHere{best, stops_midpoint(candidates[best].stops())};
    d.reason.rule = "confirm-best";
    d.reason.detail = "deviation gap between best and second-best candidate is " + cmp +
                      ": point at the best candidate and ask";
  }
  return d;
}

QuestionDecision prediction_question(const std::vector<PredictionCandidate>& candidates) {
  QuestionDecision d;
  d.reason.candidates = all_indices(candidates.size());
  if (candidates.size() < 2) {
    d.reason.rule = candidates.empty() ? "no-candidate" : "unique-candidate";
    d.reason.thesis_section = "4.1.1";
    d.reason.detail = candidates.empty() ? "no prediction candidate: nothing to ask"
                                         : "one prediction candidate: it is written to the map";
    return d;
  }
  // thesis 4.1.2: the same open question whatever the candidates.
  d.question = WhereWillYouSearchNext{};
  d.reason.rule = "open-question-prediction";
  d.reason.thesis_section = "4.1.2";
  d.reason.detail = "several prediction candidates: ask where the person will search next";
  return d;
}

Selection apply_answer(const Question& question, const Answer& answer,
                       const std::vector<std::vector<Place>>& candidate_stops,
                       const Eigen::Vector2d& person_m, std::vector<std::size_t> remaining) {
  Selection s;
  if (remaining.empty()) remaining = all_indices(candidate_stops.size());
  remaining.erase(std::remove_if(remaining.begin(), remaining.end(),
                                 [&](std::size_t i) { return i >= candidate_stops.size(); }),
                  remaining.end());
  s.remaining = remaining;
  s.reason.thesis_section = "4.3.2";
  s.reason.candidates = remaining;
  auto misfit = [&](const char* why) {
    s.reason.rule = "answer-does-not-fit";
    s.reason.detail =
        std::string(text_of(answer)) + " does not answer \"" + text_of(question) + "\": " + why;
    return s;
  };
  if (const auto* here = std::get_if<DidYouSearchHere>(&question)) {
    if (std::holds_alternative<PointedDirection>(answer)) {
      return misfit("a yes/no question");
    }
    const bool known =
        std::find(remaining.begin(), remaining.end(), here->candidate) != remaining.end();
    if (!known) return misfit("the asked candidate is not among the remaining ones");
    s.reason.candidates = {here->candidate};
    if (std::holds_alternative<Yes>(answer)) {
      // thesis 4.3.2: "Yes": the asked candidate is the result.
      s.selected = here->candidate;
      s.remaining = {here->candidate};
      s.reason.rule = "yes-selects";
      s.reason.detail = "the person confirmed the candidate pointed at";
    } else {
      // thesis 4.3.2: "No": the asked candidate is excluded.
      s.remaining.erase(std::find(s.remaining.begin(), s.remaining.end(), here->candidate));
      if (s.remaining.size() == 1) s.selected = s.remaining.front();
      s.reason.rule = "no-removes";
      s.reason.detail = "the person denied the candidate pointed at; " +
                        std::to_string(s.remaining.size()) + " remain";
    }
    return s;
  }
  const auto* pointed = std::get_if<PointedDirection>(&answer);
  if (pointed == nullptr) return misfit("an open question expects a pointed direction");
  if (remaining.empty()) return misfit("there is no candidate left");
  // thesis 4.3.2: the candidate whose direction from the person (to the centre of its stops) is
  // closest to the pointed direction.
  double best_err = 0.0;
  std::optional<std::size_t> best;
  for (std::size_t i : remaining) {
    const Eigen::Vector2d to = stops_midpoint(candidate_stops[i]) - person_m;
    if (candidate_stops[i].empty() || to.norm() == 0.0) continue;
    const double err =
        std::abs(geometry::wrap_angle(std::atan2(to.y(), to.x()) - pointed->yaw_rad));
    if (!best || err < best_err) {
      best = i;
      best_err = err;
    }
  }
  if (!best) return misfit("no candidate has a direction from the person");
  s.selected = best;
  s.remaining = {*best};
  s.reason.rule = "pointing-selects-closest-direction";
  s.reason.value = best_err;
  s.reason.detail = "candidate " + std::to_string(*best) + " lies closest to the pointed direction";
  return s;
}

}  // namespace coseek::reasoning
