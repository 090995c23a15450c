// The contract every question policy keeps, run on each policy, then each policy's own rule.

#include "coseek/reasoning/question_policy.hpp"

#include <gtest/gtest.h>

#include <functional>

#include "coseek/core/random.hpp"

namespace coseek::reasoning {
namespace {

struct PolicyCase {
  std::string label;
  std::function<std::unique_ptr<QuestionPolicy>()> make;
};

std::ostream& operator<<(std::ostream& os, const PolicyCase& c) { return os << c.label; }

// Random candidate sets of 0..5 routes over desks scattered in a 10 m square.
std::vector<RouteCandidate> random_routes(std::uint64_t seed) {
  coseek::Rng rng(coseek::derive_seed(seed, "policy-contract"));
  const int n = static_cast<int>(coseek::uniform01(rng) * 6.0);
  std::vector<RouteCandidate> out;
  for (int i = 0; i < n; ++i) {
    RouteCandidate c;
    const int stops = 1 + static_cast<int>(coseek::uniform01(rng) * 3.0);
    for (int k = 0; k < stops; ++k) {
      c.steps.push_back(RouteStep::desk(Place::desk(DeskInfo{
          10 * i + k, {10.0 * coseek::uniform01(rng), 10.0 * coseek::uniform01(rng)}, false})));
    }
    c.deviation_s = 4.0 * coseek::uniform01(rng);
    out.push_back(std::move(c));
  }
  return out;
}

std::vector<PredictionCandidate> random_predictions(std::uint64_t seed) {
  std::vector<PredictionCandidate> out;
  for (const auto& r : random_routes(seed)) {
    PredictionCandidate p;
    p.stops = r.stops();
    out.push_back(std::move(p));
  }
  return out;
}

bool same(const QuestionDecision& a, const QuestionDecision& b) {
  if (a.question.has_value() != b.question.has_value()) return false;
  if (a.question && a.question->index() != b.question->index()) return false;
  if (a.question && std::holds_alternative<DidYouSearchHere>(*a.question)) {
    const auto& x = std::get<DidYouSearchHere>(*a.question);
    const auto& y = std::get<DidYouSearchHere>(*b.question);
    if (x.candidate != y.candidate || x.point_m != y.point_m) return false;
  }
  return a.reason.rule == b.reason.rule && a.reason.candidates == b.reason.candidates;
}

class QuestionPolicyContract : public ::testing::TestWithParam<PolicyCase> {};

TEST_P(QuestionPolicyContract, NeverAsksAboutZeroOrOneCandidate) {
  const auto policy = GetParam().make();
  EXPECT_FALSE(policy->on_estimation({}).question.has_value());
  EXPECT_FALSE(policy->on_prediction({}).question.has_value());
  RouteCandidate one;
  EXPECT_FALSE(policy->on_estimation({one}).question.has_value());
  EXPECT_FALSE(policy->on_prediction({PredictionCandidate{}}).question.has_value());
}

TEST_P(QuestionPolicyContract, DecisionsAreWellFormedExplainedAndDeterministic) {
  const auto policy = GetParam().make();
  EXPECT_FALSE(policy->name().empty());
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const auto routes = random_routes(seed);
    const auto d = policy->on_estimation(routes);
    EXPECT_FALSE(d.reason.rule.empty());
    EXPECT_FALSE(d.reason.thesis_section.empty());
    EXPECT_FALSE(d.reason.detail.empty());
    for (std::size_t i : d.reason.candidates) EXPECT_LT(i, routes.size());
    if (d.question) {
      EXPECT_FALSE(std::holds_alternative<WhereWillYouSearchNext>(*d.question));
      if (const auto* here = std::get_if<DidYouSearchHere>(&*d.question)) {
        ASSERT_LT(here->candidate, routes.size());
        EXPECT_TRUE(here->point_m.isApprox(stops_midpoint(routes[here->candidate].stops())));
      }
    }
    EXPECT_TRUE(same(d, policy->on_estimation(routes)));

    const auto preds = random_predictions(seed);
    const auto p = policy->on_prediction(preds);
    EXPECT_FALSE(p.reason.rule.empty());
    for (std::size_t i : p.reason.candidates) EXPECT_LT(i, preds.size());
    if (p.question) {
      EXPECT_TRUE(std::holds_alternative<WhereWillYouSearchNext>(*p.question));
    }
    EXPECT_TRUE(same(p, policy->on_prediction(preds)));
  }
}

TEST_P(QuestionPolicyContract, AnyQuestionItAsksCanBeAnsweredToAUniqueCandidate) {
  const auto policy = GetParam().make();
  const Eigen::Vector2d person(5, 5);
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const auto routes = random_routes(seed);
    const auto d = policy->on_estimation(routes);
    if (!d.question) continue;
    const auto stops = stops_of(routes);
    Answer a = Yes{};
    if (!std::holds_alternative<DidYouSearchHere>(*d.question)) {
      const Eigen::Vector2d to = stops_midpoint(stops[0]) - person;
      a = PointedDirection{std::atan2(to.y(), to.x())};
    }
    const auto s = apply_answer(*d.question, a, stops, person);
    EXPECT_TRUE(s.selected.has_value()) << s.reason.detail;
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllPolicies, QuestionPolicyContract,
    ::testing::Values(PolicyCase{"never", [] { return make_question_policy("never"); }},
                      PolicyCase{"thesis", [] { return make_question_policy("thesis"); }},
                      PolicyCase{"thesis_reversed",
                                 [] {
                                   QuestionOptions o;
                                   o.open_question_when = OpenQuestionWhen::kDifferenceAtOrBelow;
                                   return make_question_policy("thesis", o);
                                 }}),
    [](const auto& info) { return info.param.label; });

TEST(QuestionPolicies, NeverAskPolicyNeverAsks) {
  NeverAskPolicy p;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    EXPECT_FALSE(p.on_estimation(random_routes(seed)).question.has_value());
    EXPECT_FALSE(p.on_prediction(random_predictions(seed)).question.has_value());
  }
}

TEST(QuestionPolicies, ThesisPolicyAsksWheneverCandidatesAreAmbiguous) {
  ThesisQuestionPolicy p;
  int asked = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const auto routes = random_routes(seed);
    EXPECT_EQ(p.on_estimation(routes).question.has_value(), routes.size() >= 2);
    EXPECT_EQ(p.on_prediction(random_predictions(seed)).question.has_value(), routes.size() >= 2);
    asked += routes.size() >= 2;
  }
  EXPECT_GT(asked, 10);  // the random sets do exercise the ambiguous case
}

TEST(QuestionPolicies, FactoryKnowsEveryListedName) {
  for (const auto& n : question_policy_names()) {
    const auto p = make_question_policy(n);
    ASSERT_NE(p, nullptr);
    EXPECT_EQ(p->name(), n);
  }
  EXPECT_EQ(make_question_policy("sometimes"), nullptr);
}

}  // namespace
}  // namespace coseek::reasoning
