// The person's questions to the robot (thesis 4.2, 4.3.3, 4.4), scenario by scenario.

#include "coseek/reasoning/person_questions.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace coseek::reasoning {
namespace {

using geometry::ViewpointKind;
constexpr double kDeg = geometry::kPi / 180.0;

geometry::Polygon2 box(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

const Eigen::Vector2d kRobot{1.0, 0.0};
const Eigen::Vector2d kPerson{0.0, 0.0};

TEST(PersonQuestions, AttentionWithinRange) {
  EXPECT_TRUE(attention_accepted({7.5, 0.0}, kPerson));
  EXPECT_FALSE(attention_accepted({7.7, 0.0}, kPerson));
  RobotSearchHistory h;
  h.next_viewpoint = Eigen::Vector2d{3.0, 3.0};
  const auto far = answer_person({0.0, 7.7}, kPerson, WhereWillYouSearch{}, h);
  EXPECT_EQ(far.kind, RobotAnswer::Kind::kNoAttention);
  EXPECT_EQ(far.reason.rule, "attention-out-of-range");
  EXPECT_NEAR(*far.reason.value, 7.7, 1e-12);
  EXPECT_DOUBLE_EQ(*far.reason.threshold, 7.6);
  const auto near = answer_person({0.0, 7.5}, kPerson, WhereWillYouSearch{}, h);
  EXPECT_EQ(near.kind, RobotAnswer::Kind::kPoint);
  // The robot faces the person: from (0, 7.5) straight down.
  EXPECT_NEAR(near.face_yaw_rad, -geometry::kPi / 2.0, 1e-12);
  PersonQuestionOptions wide;
  wide.attention_range_m = 8.0;
  EXPECT_EQ(answer_person({0.0, 7.7}, kPerson, WhereWillYouSearch{}, h, wide).kind,
            RobotAnswer::Kind::kPoint);
}

TEST(PersonQuestions, WhereWillAndWhereHaveYouSearched) {
  RobotSearchHistory h;
  EXPECT_EQ(answer_person(kRobot, kPerson, WhereWillYouSearch{}, h).kind,
            RobotAnswer::Kind::kCannotPoint);
  EXPECT_EQ(answer_person(kRobot, kPerson, WhereHaveYouSearched{}, h).kind,
            RobotAnswer::Kind::kCannotPoint);
  h.viewpoints = {{{2.0, 2.0}, ViewpointKind::kDesk, 1},
                  {{5.0, -1.0}, ViewpointKind::kFrontier, 4}};
  h.next_viewpoint = Eigen::Vector2d{-3.0, 1.0};
  const auto next = answer_person(kRobot, kPerson, WhereWillYouSearch{}, h);
  ASSERT_EQ(next.kind, RobotAnswer::Kind::kPoint);
  EXPECT_EQ(*next.target, Eigen::Vector2d(-3.0, 1.0));
  const auto last = answer_person(kRobot, kPerson, WhereHaveYouSearched{}, h);
  ASSERT_EQ(last.kind, RobotAnswer::Kind::kPoint);
  EXPECT_EQ(*last.target, Eigen::Vector2d(5.0, -1.0));  // the most recent, a frontier viewpoint
  EXPECT_EQ(*last.viewpoint, 1u);
}

TEST(PersonQuestions, PointingAt19And21Degrees) {
  RobotSearchHistory h;
  h.viewpoints = {{{5.0, 0.0}, ViewpointKind::kDesk, 7}};
  const auto yes = answer_person(kRobot, kPerson, HaveYouSearchedThere{19.0 * kDeg}, h);
  EXPECT_EQ(yes.kind, RobotAnswer::Kind::kYes);
  EXPECT_EQ(yes.reason.rule, "matched-desk-viewpoint");
  EXPECT_NEAR(*yes.reason.value, 19.0 * kDeg, 1e-9);
  const auto yes_right = answer_person(kRobot, kPerson, HaveYouSearchedThere{-19.0 * kDeg}, h);
  EXPECT_EQ(yes_right.kind, RobotAnswer::Kind::kYes);
  const auto no = answer_person(kRobot, kPerson, HaveYouSearchedThere{21.0 * kDeg}, h);
  EXPECT_EQ(no.kind, RobotAnswer::Kind::kNo);
  EXPECT_EQ(no.reason.rule, "no-match");
  EXPECT_EQ(answer_person(kRobot, kPerson, HaveYouSearchedThere{-21.0 * kDeg}, h).kind,
            RobotAnswer::Kind::kNo);
}

TEST(PersonQuestions, DeskViewpointsTakePrecedence) {
  RobotSearchHistory h;
  h.viewpoints = {{{0.0, 5.0}, ViewpointKind::kFrontier, 2}};  // at 90 degrees
  // Only a frontier viewpoint: it is matched.
  const auto frontier_only = answer_person(kRobot, kPerson, HaveYouSearchedThere{85.0 * kDeg}, h);
  EXPECT_EQ(frontier_only.kind, RobotAnswer::Kind::kYes);
  EXPECT_EQ(frontier_only.reason.rule, "matched-frontier-viewpoint");
  // With a desk viewpoint at 0 degrees the frontier viewpoint is no longer considered.
  h.viewpoints.push_back({{5.0, 0.0}, ViewpointKind::kDesk, 1});
  const auto ignored = answer_person(kRobot, kPerson, HaveYouSearchedThere{85.0 * kDeg}, h);
  EXPECT_EQ(ignored.kind, RobotAnswer::Kind::kNo);
  ASSERT_EQ(ignored.reason.candidates.size(), 1u);
  EXPECT_EQ(ignored.reason.candidates[0], 1u);  // only the desk viewpoint was looked at
  const auto desk = answer_person(kRobot, kPerson, HaveYouSearchedThere{5.0 * kDeg}, h);
  EXPECT_EQ(desk.kind, RobotAnswer::Kind::kYes);
  EXPECT_EQ(*desk.viewpoint, 1u);
}

TEST(PersonQuestions, ClusterOfThreeDesksHitBetweenTwoDesks) {
  RobotSearchHistory h;
  // Three searched desks in a row at x = 6..7, 1 m gaps; no viewpoints recorded.
  h.searched_desks = {box(6.0, -3.0, 7.0, -2.0), box(6.0, -1.0, 7.0, 0.0), box(6.0, 1.0, 7.0, 2.0)};
  h.searched_desk_ids = {11, 12, 13};
  // Between desk 12 and desk 13: towards (6.5, 0.5), through the gap.
  const double between = std::atan2(0.5, 6.5);
  ASSERT_FALSE(geometry::first_desk_hit(kPerson, between, h.searched_desks, 20.0).has_value());
  const auto yes = answer_person(kRobot, kPerson, HaveYouSearchedThere{between}, h);
  ASSERT_EQ(yes.kind, RobotAnswer::Kind::kYes);
  EXPECT_EQ(yes.reason.rule, "hit-desk-cluster");
  EXPECT_EQ(yes.reason.thesis_section, "4.4.2");
  // Clusters are tried by size: the pair {12, 13} is the first whose extent covers the gap.
  EXPECT_EQ(yes.cluster_desk_ids, (std::vector<int>{12, 13}));
  // Another row of three searched desks: the gap between the lower two is searched too.
  PersonQuestionOptions three;
  three.clusters.max_gap_m = 1.5;
  RobotSearchHistory h3 = h;
  h3.searched_desks = {box(6.0, -1.0, 7.0, 0.0), box(6.0, 1.0, 7.0, 2.0), box(6.0, 3.0, 7.0, 4.0)};
  const double gap_12 = std::atan2(0.5, 6.5);
  ASSERT_FALSE(geometry::first_desk_hit(kPerson, gap_12, h3.searched_desks, 20.0).has_value());
  EXPECT_EQ(answer_person(kRobot, kPerson, HaveYouSearchedThere{gap_12}, h3, three).kind,
            RobotAnswer::Kind::kYes);
  // Beyond the outer edge of the cluster: no.
  const double outside = std::atan2(3.0, 6.0);
  EXPECT_EQ(answer_person(kRobot, kPerson, HaveYouSearchedThere{outside}, h).kind,
            RobotAnswer::Kind::kNo);
  // Desks too far apart to be clustered: the gap is not searched.
  PersonQuestionOptions tight;
  tight.clusters.max_gap_m = 0.5;
  EXPECT_EQ(answer_person(kRobot, kPerson, HaveYouSearchedThere{between}, h, tight).kind,
            RobotAnswer::Kind::kNo);
  // Single desks only: the gap is not searched.
  PersonQuestionOptions single;
  single.clusters.max_desks = 1;
  EXPECT_EQ(answer_person(kRobot, kPerson, HaveYouSearchedThere{between}, h, single).kind,
            RobotAnswer::Kind::kNo);
}

}  // namespace
}  // namespace coseek::reasoning
