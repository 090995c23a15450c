#include "coseek/reasoning/person_questions.hpp"

#include <cmath>
#include <sstream>

#include "coseek/geometry/angles.hpp"

namespace coseek::reasoning {

const char* text_of(const PersonQuestion& q) {
  if (std::holds_alternative<WhereWillYouSearch>(q)) return "Where will you search?";
  if (std::holds_alternative<WhereHaveYouSearched>(q)) return "Where have you searched?";
  return "Have you searched there?";
}

const char* to_string(RobotAnswer::Kind k) {
  switch (k) {
    case RobotAnswer::Kind::kNoAttention:
      return "no-attention";
    case RobotAnswer::Kind::kPoint:
      return "point";
    case RobotAnswer::Kind::kCannotPoint:
      return "cannot-point";
    case RobotAnswer::Kind::kYes:
      return "yes";
    case RobotAnswer::Kind::kNo:
      return "no";
  }
  return "?";
}

bool attention_accepted(const Eigen::Vector2d& robot, const Eigen::Vector2d& person,
                        const PersonQuestionOptions& options) {
  // thesis 4.2: within 7.6 m (the outer bound of public distance), bound included.
  return (person - robot).norm() <= options.attention_range_m;
}

namespace {

RobotAnswer point_at(RobotAnswer a, const std::optional<Eigen::Vector2d>& target, const char* rule,
                     const char* detail_yes, const char* detail_no) {
  a.reason.rule = rule;
  a.reason.thesis_section = "4.3.3";
  if (target) {
    a.kind = RobotAnswer::Kind::kPoint;
    a.target = target;
    a.reason.detail = detail_yes;
  } else {
    a.kind = RobotAnswer::Kind::kCannotPoint;
    a.reason.detail = detail_no;
  }
  return a;
}

}  // namespace

RobotAnswer answer_person(const Eigen::Vector2d& robot, const Eigen::Vector2d& person,
                          const PersonQuestion& question, const RobotSearchHistory& history,
                          const PersonQuestionOptions& options) {
  RobotAnswer a;
  const double distance_m = (person - robot).norm();
  if (!attention_accepted(robot, person, options)) {
    a.kind = RobotAnswer::Kind::kNoAttention;
    a.reason = {"attention-out-of-range",
                "4.2",
                "the person is beyond the attention range: the robot does not respond",
                {},
                distance_m,
                options.attention_range_m};
    return a;
  }
  // thesis 4.3.3: the robot turns to face the person before answering.
  a.face_yaw_rad = geometry::bearing(robot, person);

  if (std::holds_alternative<WhereWillYouSearch>(question)) {
    // thesis 4.3.3: point at the next search location from the action planning.
    return point_at(a, history.next_viewpoint, "point-next-viewpoint",
                    "points at the next planned viewpoint", "no viewpoint is planned");
  }
  if (std::holds_alternative<WhereHaveYouSearched>(question)) {
    // thesis 4.3.3: point at the most recent search destination.
    std::optional<Eigen::Vector2d> last;
    if (!history.viewpoints.empty()) last = history.viewpoints.back().position;
    RobotAnswer r =
        point_at(a, last, "point-last-viewpoint", "points at the most recent search destination",
                 "the robot has not searched anywhere yet");
    if (last) r.viewpoint = history.viewpoints.size() - 1;
    return r;
  }

  const double yaw = std::get<HaveYouSearchedThere>(question).pointing_yaw_rad;
  bool has_desk_viewpoint = false;
  for (const auto& v : history.viewpoints) {
    has_desk_viewpoint = has_desk_viewpoint || v.kind == geometry::ViewpointKind::kDesk;
  }
  // thesis 4.4.1: desk viewpoints take precedence; frontier viewpoints only without any.
  if (const auto m = geometry::match_pointing(person, yaw, history.viewpoints, options.pointing)) {
    const auto& v = history.viewpoints[m->viewpoint];
    a.kind = RobotAnswer::Kind::kYes;
    a.viewpoint = m->viewpoint;
    a.target = v.position;
    a.reason = {v.kind == geometry::ViewpointKind::kDesk ? "matched-desk-viewpoint"
                                                         : "matched-frontier-viewpoint",
                "4.4.1",
                std::string("the pointing direction is within the margin of a recorded ") +
                    (v.kind == geometry::ViewpointKind::kDesk ? "desk" : "frontier") + " viewpoint",
                {m->viewpoint},
                m->deviation_rad,
                options.pointing.margin_rad};
    return a;
  }
  // thesis 4.4.2: clusters of up to 3 searched desks, hit within the hull's angular extent.
  const auto clusters = geometry::desk_clusters(history.searched_desks, options.clusters);
  for (const auto& c : clusters) {
    if (!geometry::pointing_hits(person, yaw, c.hull)) continue;
    a.kind = RobotAnswer::Kind::kYes;
    for (std::size_t i : c.desks) {
      a.cluster_desk_ids.push_back(i < history.searched_desk_ids.size()
                                       ? history.searched_desk_ids[i]
                                       : static_cast<int>(i));
    }
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (const auto& p : c.hull) centre += p;
    if (!c.hull.empty()) a.target = centre / static_cast<double>(c.hull.size());
    a.reason = {"hit-desk-cluster",
                "4.4.2",
                "the pointing direction lies within the angles a cluster of searched desks "
                "subtends from the person",
                c.desks,
                static_cast<double>(c.desks.size()),
                static_cast<double>(options.clusters.max_desks)};
    return a;
  }
  a.kind = RobotAnswer::Kind::kNo;
  std::vector<std::size_t> looked;
  for (std::size_t i = 0; i < history.viewpoints.size(); ++i) {
    if (!has_desk_viewpoint || history.viewpoints[i].kind == geometry::ViewpointKind::kDesk) {
      looked.push_back(i);
    }
  }
  a.reason = {"no-match",
              "4.4.1",
              std::string("no recorded ") + (has_desk_viewpoint ? "desk" : "frontier") +
                  " viewpoint within the margin and no searched desk cluster in that direction",
              looked,
              std::nullopt,
              options.pointing.margin_rad};
  return a;
}

}  // namespace coseek::reasoning
