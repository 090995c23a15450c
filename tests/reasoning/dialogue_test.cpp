// Robot-to-person questions and answer processing (thesis 4.1.2, 4.3.2).

#include "coseek/reasoning/dialogue.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "coseek/geometry/pose.hpp"

namespace coseek::reasoning {
namespace {

using geometry::deg_to_rad;

Place desk_at(int id, double x, double y) { return Place::desk(DeskInfo{id, {x, y}, false}); }
Place frontier_at(int id, double x, double y) {
  return Place::frontier(FrontierInfo{id, {x, y}, 1.0, true});
}

RouteCandidate candidate(double deviation_s, std::vector<RouteStep> steps) {
  RouteCandidate c;
  c.steps = std::move(steps);
  c.deviation_s = deviation_s;
  return c;
}

// Best (deviation 0.5 s) visits D1 (0,0), D2 (2,0) then the unknown F1 (2,2) -> F2 (4,2).
std::vector<RouteCandidate> two_candidates(double second_deviation_s) {
  return {candidate(second_deviation_s, {RouteStep::desk(desk_at(3, 9, 9))}),
          candidate(0.5, {RouteStep::desk(desk_at(1, 0, 0)), RouteStep::desk(desk_at(2, 2, 0)),
                          RouteStep::passage(frontier_at(1, 2, 2), frontier_at(2, 4, 2))})};
}

TEST(Dialogue, ThesisRuleAsWrittenOpenQuestionWhenGapExceedsThreshold) {
  QuestionOptions o;                                     // threshold 2 s, open question above it
  auto q = estimation_question(two_candidates(3.0), o);  // gap 2.5 s
  ASSERT_TRUE(q.question.has_value());
  EXPECT_TRUE(std::holds_alternative<WhereDidYouSearch>(*q.question));
  EXPECT_EQ(q.reason.rule, "open-question");
  EXPECT_EQ(q.reason.thesis_section, "4.1.2");
  EXPECT_DOUBLE_EQ(*q.reason.value, 2.5);
  EXPECT_DOUBLE_EQ(*q.reason.threshold, 2.0);
  EXPECT_EQ(q.reason.candidates, (std::vector<std::size_t>{1, 0}));
  q = estimation_question(two_candidates(2.4), o);  // gap 1.9 s
  ASSERT_TRUE(q.question.has_value());
  ASSERT_TRUE(std::holds_alternative<DidYouSearchHere>(*q.question));
  EXPECT_EQ(std::get<DidYouSearchHere>(*q.question).candidate, 1u);
  // Exactly at the threshold does not exceed it.
  q = estimation_question(two_candidates(2.5), o);
  EXPECT_TRUE(std::holds_alternative<DidYouSearchHere>(*q.question));
}

TEST(Dialogue, ReversedComparisonDirection) {
  QuestionOptions o;
  o.open_question_when = OpenQuestionWhen::kDifferenceAtOrBelow;
  auto q = estimation_question(two_candidates(3.0), o);
  EXPECT_TRUE(std::holds_alternative<DidYouSearchHere>(*q.question));
  q = estimation_question(two_candidates(2.4), o);
  EXPECT_TRUE(std::holds_alternative<WhereDidYouSearch>(*q.question));
  q = estimation_question(two_candidates(2.5), o);
  EXPECT_TRUE(std::holds_alternative<WhereDidYouSearch>(*q.question));
  o.deviation_gap_threshold_s = 5.0;
  q = estimation_question(two_candidates(3.0), o);
  EXPECT_TRUE(std::holds_alternative<WhereDidYouSearch>(*q.question));
}

TEST(Dialogue, PointsAtTheMidpointOfTheBestCandidatesStops) {
  const auto q = estimation_question(two_candidates(2.0));
  ASSERT_TRUE(std::holds_alternative<DidYouSearchHere>(*q.question));
  const auto& here = std::get<DidYouSearchHere>(*q.question);
  // (0,0), (2,0), (2,2), (4,2): mean (2, 1).
  EXPECT_NEAR(here.point_m.x(), 2.0, 1e-12);
  EXPECT_NEAR(here.point_m.y(), 1.0, 1e-12);
  // Leaving and re-entering at one frontier counts that frontier once.
  RouteCandidate c =
      candidate(0.0, {RouteStep::desk(desk_at(1, 0, 0)),
                      RouteStep::passage(frontier_at(1, 3, 3), frontier_at(1, 3, 3))});
  EXPECT_EQ(c.stops().size(), 2u);
  EXPECT_NEAR(stops_midpoint(c.stops()).x(), 1.5, 1e-12);
}

TEST(Dialogue, DialogueContinuesOnTheRemainingCandidates) {
  // Three candidates; the best one (index 1) was denied, so the next question compares 0 and 2.
  std::vector<RouteCandidate> c = two_candidates(3.0);
  c.push_back(candidate(3.5, {RouteStep::desk(desk_at(4, 1, 1))}));
  auto q = estimation_question(c, {}, {0, 2});
  ASSERT_TRUE(q.question.has_value());
  ASSERT_TRUE(std::holds_alternative<DidYouSearchHere>(*q.question));  // gap 0.5 s
  EXPECT_EQ(std::get<DidYouSearchHere>(*q.question).candidate, 0u);
  EXPECT_EQ(q.reason.candidates, (std::vector<std::size_t>{0, 2}));
  q = estimation_question(c, {}, {2});
  EXPECT_FALSE(q.question.has_value());
  EXPECT_EQ(q.reason.rule, "unique-candidate");
  EXPECT_EQ(q.reason.candidates, (std::vector<std::size_t>{2}));
}

TEST(Dialogue, NoQuestionForZeroOrOneCandidate) {
  EXPECT_FALSE(estimation_question({}).question.has_value());
  const auto one = estimation_question({candidate(1.0, {})});
  EXPECT_FALSE(one.question.has_value());
  EXPECT_EQ(one.reason.rule, "unique-candidate");
  EXPECT_FALSE(prediction_question({PredictionCandidate{}}).question.has_value());
  const auto several = prediction_question({PredictionCandidate{}, PredictionCandidate{}});
  ASSERT_TRUE(several.question.has_value());
  EXPECT_TRUE(std::holds_alternative<WhereWillYouSearchNext>(*several.question));
  EXPECT_STREQ(text_of(*several.question), "Where will you search next?");
}

std::vector<std::vector<Place>> stops_around(const std::vector<double>& angles_deg, double r_m,
                                             const Eigen::Vector2d& person) {
  std::vector<std::vector<Place>> out;
  int id = 0;
  for (double a : angles_deg) {
    const Eigen::Vector2d centre =
        person + r_m * Eigen::Vector2d(std::cos(deg_to_rad(a)), std::sin(deg_to_rad(a)));
    // Two desks either side of the centre: the midpoint is the centre.
    const Eigen::Vector2d side(0.3, -0.2);
    out.push_back({desk_at(id, centre.x() + side.x(), centre.y() + side.y()),
                   desk_at(id + 1, centre.x() - side.x(), centre.y() - side.y())});
    id += 2;
  }
  return out;
}

TEST(Dialogue, YesSelectsAndNoRemoves) {
  const Eigen::Vector2d person(1, 1);
  const auto stops = stops_around({0, 90, 180}, 3.0, person);
  const Question q = DidYouSearchHere{1, stops_midpoint(stops[1])};
  auto s = apply_answer(q, Yes{}, stops, person);
  ASSERT_TRUE(s.selected.has_value());
  EXPECT_EQ(*s.selected, 1u);
  EXPECT_EQ(s.remaining, (std::vector<std::size_t>{1}));
  EXPECT_EQ(s.reason.rule, "yes-selects");
  s = apply_answer(q, No{}, stops, person);
  EXPECT_FALSE(s.selected.has_value());
  EXPECT_EQ(s.remaining, (std::vector<std::size_t>{0, 2}));
  EXPECT_EQ(s.reason.rule, "no-removes");
  // With two left, No leaves the other one, which is then selected.
  s = apply_answer(DidYouSearchHere{2, Eigen::Vector2d::Zero()}, No{}, stops, person, {0, 2});
  ASSERT_TRUE(s.selected.has_value());
  EXPECT_EQ(*s.selected, 0u);
}

TEST(Dialogue, PointedDirectionSelectsClosestCandidateAcrossTheSeam) {
  const Eigen::Vector2d person(-2, 5);
  const auto stops = stops_around({170, -100, 0}, 4.0, person);
  // -175 deg is 15 deg from 170 deg across +-pi, 75 deg from -100 deg.
  auto s = apply_answer(WhereDidYouSearch{}, PointedDirection{deg_to_rad(-175)}, stops, person);
  ASSERT_TRUE(s.selected.has_value());
  EXPECT_EQ(*s.selected, 0u);
  EXPECT_NEAR(*s.reason.value, deg_to_rad(15), 1e-9);
  EXPECT_EQ(s.reason.rule, "pointing-selects-closest-direction");
  s = apply_answer(WhereWillYouSearchNext{}, PointedDirection{deg_to_rad(-130)}, stops, person);
  EXPECT_EQ(*s.selected, 1u);
  s = apply_answer(WhereWillYouSearchNext{}, PointedDirection{deg_to_rad(181)}, stops, person);
  EXPECT_EQ(*s.selected, 0u);
  s = apply_answer(WhereDidYouSearch{}, PointedDirection{deg_to_rad(20)}, stops, person);
  EXPECT_EQ(*s.selected, 2u);
  // Restricted to the remaining ones.
  s = apply_answer(WhereDidYouSearch{}, PointedDirection{deg_to_rad(-175)}, stops, person, {1, 2});
  EXPECT_EQ(*s.selected, 1u);
}

TEST(Dialogue, AnswersThatDoNotFitTheQuestion) {
  const Eigen::Vector2d person(0, 0);
  const auto stops = stops_around({0, 90}, 3.0, person);
  auto s = apply_answer(WhereDidYouSearch{}, Yes{}, stops, person);
  EXPECT_FALSE(s.selected.has_value());
  EXPECT_EQ(s.reason.rule, "answer-does-not-fit");
  s = apply_answer(DidYouSearchHere{0, Eigen::Vector2d::Zero()}, PointedDirection{0.0}, stops,
                   person);
  EXPECT_EQ(s.reason.rule, "answer-does-not-fit");
  s = apply_answer(DidYouSearchHere{5, Eigen::Vector2d::Zero()}, Yes{}, stops, person);
  EXPECT_EQ(s.reason.rule, "answer-does-not-fit");
}

}  // namespace
}  // namespace coseek::reasoning
