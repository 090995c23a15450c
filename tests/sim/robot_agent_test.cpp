#include "coseek/robot/robot_agent.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "coseek/core/random.hpp"
#include "coseek/geometry/angles.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensors.hpp"
#include "coseek/sim/tour.hpp"

namespace coseek::sim {
namespace {

using robot::OracleFeed;
using robot::RobotAgent;
using robot::RobotOptions;
using robot::RobotQuestion;
using robot::RobotReply;
using robot::RobotSearchedDesk;
using robot::RobotSensors;
using robot::RobotStepResult;
using robot::RobotTiming;

Wall wall(double x0, double y0, double x1, double y1) {
  Wall w;
  w.from = {x0, y0};
  w.to = {x1, y1};
  return w;
}

// Two rooms (4.5 m x 5 m each) joined by a 1.4 m door, a desk in each (one rotated), a shelf,
// and an apple on desk 2 in the room the robot does not start in.
Scene room() {
  Scene s;
  s.name = "rooms";
  s.walls = {wall(0, 0, 9, 0), wall(9, 0, 9, 5), wall(9, 5, 0, 5), wall(0, 5, 0, 0),
             wall(4.5, 0, 4.5, 3.6)};
  Desk d;
  d.id = 1;
  d.center = {2.6, 1.2};
  s.desks.push_back(d);
  d.id = 2;
  d.center = {6.9, 2.4};
  d.yaw_rad = 0.3;
  s.desks.push_back(d);
  Box shelf;
  shelf.name = "shelf";
  shelf.kind = "shelf";
  shelf.center = {1.2, 4.75};
  shelf.size_m = {1.5, 0.4, 1.8};
  s.boxes.push_back(shelf);
  s.targets.fixed = {{2, {0.25, 0.1}}};
  s.robot_start = {1.0, 2.5, 0.0};
  s.person_start = {8.5, 0.5, 0.0};
  return s;
}

// The world side of the robot's sensors over the renderer (what the run loop does, without the
// person). With `fixed_camera`, every frame comes from that camera pose (jittered by 3 mm so
// that frames are integrated), whatever the robot does.
class RenderSensors final : public RobotSensors {
 public:
  RenderSensors(const Scene& scene, std::uint64_t seed, CameraOptions camera = {})
      : renderer_(build_primitives(scene, place_targets(scene, seed)), camera),
        rng_(coseek::derive_seed(seed, "sensors")) {}

  mapping::LaserScan scan(const geometry::Pose2& base, double time_s) override {
    return renderer_.scan(base, time_s, rng_);
  }
  const perception::RgbdFrame& rgbd(const geometry::Pose2& base, double pan_rad, double tilt_rad,
                                    double time_s) override {
    if (person_ahead) {
      // The person stands 1.8 m in front of the camera while `person_ahead(t)` says so.
      const double yaw = base.yaw + pan_rad;
      std::optional<Eigen::Vector2d> at;
      if (person_ahead(time_s))
        at = base.position() + 1.8 * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
      renderer_.set_person(at);
      if (at) person_positions.push_back(*at);
    }
    if (person_at) {
      const std::optional<Eigen::Vector2d> at = person_at(time_s);
      renderer_.set_person(at);
      if (at) person_positions.push_back(*at);
    }
    Eigen::Isometry3d pose = camera_pose(base, pan_rad, tilt_rad, HeadOptions{});
    if (camera_at) {
      pose = camera_at(time_s);
      pose.translation().x() += (++frames_ % 2) * 0.003;
    } else if (fixed_camera) {
      pose = *fixed_camera;
      pose.translation().x() += (++frames_ % 2) * 0.003;
    }
    renderer_.render_rgbd(pose, time_s, rng_, frame_);
    return frame_;
  }

  std::optional<Eigen::Isometry3d> fixed_camera;
  std::function<bool(double)> person_ahead;
  // Scripted scenes: the person's floor position (none: absent) and the camera, by time.
  std::function<std::optional<Eigen::Vector2d>(double)> person_at;
  std::function<Eigen::Isometry3d(double)> camera_at;
  std::vector<Eigen::Vector2d> person_positions;

 private:
  Renderer renderer_;
  coseek::Rng rng_;
  perception::RgbdFrame frame_;
  int frames_ = 0;
};

bool inside(const Desk& d, const Eigen::Vector2d& p) {
  const Eigen::Vector2d q = geometry::Pose2{d.center.x(), d.center.y(), d.yaw_rad}.position();
  const Eigen::Vector2d local = Eigen::Rotation2Dd(-d.yaw_rad) * (p - q);
  return std::abs(local.x()) <= 0.5 * d.size_m.x() && std::abs(local.y()) <= 0.5 * d.size_m.y();
}

// One exploration of the room, shared by the tests that only look at its outcome.
struct Exploration {
  Scene scene = room();
  std::vector<Target> targets;
  std::unique_ptr<RobotAgent> robot;
  EventLog log;
  std::vector<RobotSearchedDesk> searched;
  std::vector<Eigen::Vector3d> detections;
  std::vector<geometry::Pose2> collisions;  // poses whose footprint touched an obstacle
  double end_s = 0.0;
};

const Exploration& exploration() {
  static const std::unique_ptr<Exploration> run = [] {
    auto e = std::make_unique<Exploration>();
    const std::uint64_t seed = 7;
    e->targets = place_targets(e->scene, seed);
    RenderSensors sensors(e->scene, seed);
    RobotOptions o;
    e->robot = std::make_unique<RobotAgent>(e->scene.robot_start, robot::Condition::kNone, o,
                                            coseek::derive_seed(seed, "robot"), &e->log);
    // The true free floor for a 0.2 m disc (the planner inflates by 0.25 m).
    NavigationOptions nav_options;
    nav_options.robot_radius_m = 0.2;
    const NavigationGrid truth = build_navigation_grid(e->scene, nav_options);
    double done_s = -1.0;
    for (int k = 0; k < 3000; ++k) {
      const double t = 0.1 * k;
      const RobotStepResult r = e->robot->step(t, 0.1, sensors);
      e->searched.insert(e->searched.end(), r.searched_desks.begin(), r.searched_desks.end());
      e->detections.insert(e->detections.end(), r.target_detections.begin(),
                           r.target_detections.end());
      if (!truth.free_at(e->robot->pose().position())) e->collisions.push_back(e->robot->pose());
      e->end_s = t;
      if (done_s < 0.0 && e->searched.size() >= 2 && !e->detections.empty()) done_s = t;
      if (done_s >= 0.0 && t > done_s + 5.0) break;
    }
    if (const char* dump = std::getenv("ROBOT_TEST_DEBUG")) {
      std::ofstream(dump) << e->log.text();
      const RobotTiming& tm = e->robot->timing();
      std::cerr << "sim " << e->end_s << " s: laser " << tm.laser_s << " mapping " << tm.mapping_s
                << " perception " << tm.perception_s << " reasoning " << tm.reasoning_s
                << " navigation " << tm.navigation_s << "\n";
    }
    return e;
  }();
  return *run;
}

TEST(RobotAgent, ExploresTheRoomAndDetectsItsDesks) {
  const Exploration& e = exploration();
  // Every true desk is matched by a detected desk whose centre lies on it and whose area is
  // close to the true top's.
  for (const Desk& truth : e.scene.desks) {
    const perception::Desk* match = nullptr;
    for (const perception::Desk& d : e.robot->desks()) {
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      for (const auto& p : d.polygon) c += p;
      c /= static_cast<double>(d.polygon.size());
      if ((c - truth.center).norm() < 0.15) match = &d;
    }
    ASSERT_NE(match, nullptr) << "desk " << truth.id << " not detected";
    EXPECT_NEAR(match->top_height_m, truth.top_height_m, 0.05);
    const double true_area = truth.size_m.x() * truth.size_m.y();
    EXPECT_NEAR(match->area_m2, true_area, 0.25 * true_area) << "desk " << truth.id;
  }
  EXPECT_EQ(e.robot->desks().size(), e.scene.desks.size());
  // Both desks reported searched, once each, each on a true desk.
  ASSERT_EQ(e.searched.size(), 2u) << "ended at " << e.end_s << " s";
  std::vector<int> hit;
  for (const RobotSearchedDesk& s : e.searched) {
    for (const Desk& d : e.scene.desks)
      if (inside(d, s.centre_m)) hit.push_back(d.id);
  }
  std::sort(hit.begin(), hit.end());
  EXPECT_EQ(hit, (std::vector<int>{1, 2}));
  EXPECT_GT(e.robot->distance_m(), 1.0);
  EXPECT_GT(e.robot->counters().decisions, 5u);
}

TEST(RobotAgent, FindsTheAppleOnADesk) {
  const Exploration& e = exploration();
  ASSERT_EQ(e.targets.size(), 1u);
  ASSERT_EQ(e.detections.size(), 1u) << "each apple is reported once";
  EXPECT_LT((e.detections[0] - e.targets[0].center).norm(), 0.1);
}

TEST(RobotAgent, NeverDrivesIntoAnObstacle) {
  const Exploration& e = exploration();
  EXPECT_TRUE(e.collisions.empty())
      << e.collisions.size() << " poses in collision, first at (" << e.collisions.front().x << ", "
      << e.collisions.front().y << ")";
}

TEST(RobotAgent, AnswersHaveYouSearchedThereAboutASearchedDesk) {
  const Exploration& e = exploration();
  ASSERT_FALSE(e.searched.empty());
  // The person stands in free space and points at the searched desk 1, then at the empty wall.
  const Eigen::Vector2d person(3.0, 3.0);
  const Desk& d1 = *e.scene.find_desk(1);
  RobotAgent& robot = *e.robot;
  const reasoning::PersonQuestion at_desk =
      reasoning::HaveYouSearchedThere{geometry::bearing(person, d1.center)};
  const RobotReply yes = robot.answer(at_desk, person, e.end_s);
  EXPECT_EQ(yes.answer.kind, reasoning::RobotAnswer::Kind::kYes) << yes.answer.reason.detail;
  ASSERT_FALSE(yes.indicated_points_m.empty());
  bool on_desk = false;
  for (const auto& p : yes.indicated_points_m)
    on_desk = on_desk || inside(d1, p) || (p - d1.center).norm() < 1.2;
  EXPECT_TRUE(on_desk);
  // Straight up toward the wall above the person: nothing searched there.
  const reasoning::PersonQuestion at_wall = reasoning::HaveYouSearchedThere{geometry::kPi / 2};
  const RobotReply no = robot.answer(at_wall, person, e.end_s);
  EXPECT_EQ(no.answer.kind, reasoning::RobotAnswer::Kind::kNo) << no.answer.reason.detail;
}

// The searched rule with frames from a fixed camera above desk 1, looking straight down.
std::size_t searched_from_above(double camera_x_offset_m) {
  Scene s = room();
  s.targets.fixed.clear();
  s.targets.count = 0;
  RenderSensors sensors(s, 3);
  const Desk& d = *s.find_desk(1);
  Eigen::Isometry3d cam = Eigen::Isometry3d::Identity();
  // Optical z down, x along world x, y along world -y.
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  cam.linear() = r;
  cam.translation() = Eigen::Vector3d(d.center.x() + camera_x_offset_m, d.center.y(), 2.5);
  sensors.fixed_camera = cam;
  RobotAgent robot(s.robot_start, robot::Condition::kNone, RobotOptions{}, 3, nullptr);
  std::size_t searched = 0;
  for (int k = 0; k < 60; ++k) searched += robot.step(0.1 * k, 0.1, sensors).searched_desks.size();
  // The desk is detected either way.
  if (std::getenv("ROBOT_TEST_DEBUG")) {
    for (const auto& desk : robot.desks()) {
      std::cerr << "desk " << desk.id << " area " << desk.area_m2 << " top " << desk.top_height_m;
      for (const auto& p : desk.polygon) std::cerr << " (" << p.x() << "," << p.y() << ")";
      std::cerr << "\n";
    }
    std::cerr << robot.counters().frames << " frames\n";
  }
  bool detected = false;
  for (const auto& desk : robot.desks()) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& p : desk.polygon) c += p;
    detected = detected || inside(d, c / static_cast<double>(desk.polygon.size()));
  }
  EXPECT_TRUE(detected);
  return searched;
}

TEST(RobotAgent, DeskSeenWholeCountsAsSearched) { EXPECT_EQ(searched_from_above(0.0), 1u); }

TEST(RobotAgent, DeskSeenHalfDoesNotCount) {
  // The image border at desk height (half width 1.78 m x tan 29 deg = 0.99 m) runs through the
  // desk's middle: its polygon is the visible half, bounded by unseen space on the cut side.
  EXPECT_EQ(searched_from_above(0.99), 0u);
}

// Lines of the log with this type, parsed.
std::vector<nlohmann::json> events_of(const EventLog& log, const std::string& type) {
  std::vector<nlohmann::json> out;
  for (const std::string& line : log.lines()) {
    nlohmann::json j = nlohmann::json::parse(line);
    if (j["type"] == type) out.push_back(j);
  }
  return out;
}

TEST(RobotAgent, EstimatesThePersonsRouteAndAsksWhenItMayAsk) {
  // The person is in view for the first second, away for 14 s, then back in front of the robot.
  const Scene s = room();
  RenderSensors sensors(s, 5);
  sensors.person_ahead = [](double t) { return t < 1.0 || t >= 15.0; };
  EventLog log;
  RobotOptions o;
  o.ask_cooldown_s = 5.0;  // the prediction question at the start must not block the estimation's
  RobotAgent robot(s.robot_start, robot::Condition::kRobotOnly, o, 5, &log);
  std::vector<RobotQuestion> asked;
  for (int k = 0; k < 300; ++k) {
    const double t = 0.1 * k;
    (void)robot.step(t, 0.1, sensors);
    if (auto q = robot.want_to_ask(t)) {
      asked.push_back(*q);
      // Yes/no questions get "No", open ones a pointing toward +x.
      const reasoning::Answer a = std::holds_alternative<reasoning::DidYouSearchHere>(q->question)
                                      ? reasoning::Answer{reasoning::No{}}
                                      : reasoning::Answer{reasoning::PointedDirection{0.0}};
      robot.hear(*q, a, t);
    }
  }
  const auto estimations = events_of(log, "estimation");
  ASSERT_FALSE(estimations.empty());
  const auto& e = estimations.front();
  EXPECT_LT(e["from_s"].get<double>(), 1.0);
  EXPECT_GE(e["to_s"].get<double>(), 15.0);
  EXPECT_NEAR(e["elapsed_s"].get<double>(), e["to_s"].get<double>() - e["from_s"].get<double>(),
              1e-9);
  ASSERT_GE(e["candidates"].size(), 2u) << e.dump();
  // Several candidates in robot_only: the robot asked about that interval and heard the answer.
  const RobotQuestion* about = nullptr;
  for (const auto& q : asked)
    if (q.about_from_s == e["from_s"].get<double>() && q.about_to_s == e["to_s"].get<double>())
      about = &q;
  ASSERT_NE(about, nullptr) << asked.size() << " questions";
  EXPECT_FALSE(std::holds_alternative<reasoning::WhereWillYouSearchNext>(about->question));
  EXPECT_EQ(events_of(log, "question").size(), asked.size());
  const auto answers = events_of(log, "answer");
  ASSERT_EQ(answers.size(), asked.size());
  // The same in `none`: the candidates stay unresolved, nothing is asked.
  RenderSensors sensors2(s, 5);
  sensors2.person_ahead = sensors.person_ahead;
  EventLog log2;
  RobotAgent quiet(s.robot_start, robot::Condition::kNone, RobotOptions{}, 5, &log2);
  for (int k = 0; k < 200; ++k) {
    (void)quiet.step(0.1 * k, 0.1, sensors2);
  }
  EXPECT_FALSE(events_of(log2, "estimation").empty());
  EXPECT_TRUE(events_of(log2, "question-planned").empty());
  // Unresolved candidates: exactly the desks on every candidate route are marked searched by the
  // person (recomputed here from the logged candidates).
  for (const auto& est : events_of(log2, "estimation")) {
    if (est["candidates"].size() < 2) continue;
    std::set<int> common;
    for (std::size_t k = 0; k < est["candidates"].size(); ++k) {
      std::set<int> ids;
      for (const auto& stop : est["candidates"][k]["stops"]) {
        const std::string text = stop.get<std::string>();
        if (text.rfind("desk ", 0) == 0) ids.insert(std::stoi(text.substr(5)));
      }
      if (k == 0) {
        common = ids;
      } else {
        std::set<int> both;
        for (int id : common)
          if (ids.count(id)) both.insert(id);
        common = both;
      }
    }
    EXPECT_EQ(est["common_desks"].get<std::vector<int>>(),
              std::vector<int>(common.begin(), common.end()))
        << est.dump();
  }
}

TEST(RobotAgent, EstimationQuestionWaitsOutTheCooldown) {
  // As above, with the default cooldown: the prediction question at the start is answered at
  // once, so the person's return at 15 s falls into the cooldown. The estimation question about
  // the 14 s away is asked once the cooldown has passed, not lost.
  const Scene s = room();
  RenderSensors sensors(s, 5);
  sensors.person_ahead = [](double t) { return t < 1.0 || t >= 15.0; };
  EventLog log;
  const RobotOptions o;
  RobotAgent robot(s.robot_start, robot::Condition::kRobotOnly, o, 5, &log);
  std::vector<std::pair<double, RobotQuestion>> asked;
  for (int k = 0; k < 450; ++k) {
    const double t = 0.1 * k;
    (void)robot.step(t, 0.1, sensors);
    if (auto q = robot.want_to_ask(t)) {
      asked.emplace_back(t, *q);
      robot.dialogue_ended(t);
      robot.hear(*q, reasoning::Answer{reasoning::PointedDirection{0.0}}, t);
    }
  }
  ASSERT_FALSE(asked.empty());
  EXPECT_LT(asked.front().first, 15.0);
  const auto estimations = events_of(log, "estimation");
  ASSERT_FALSE(estimations.empty());
  const auto& e = estimations.front();
  ASSERT_GE(e["candidates"].size(), 2u) << e.dump();
  const double first_end_s = asked.front().first;
  ASSERT_LT(e["t"].get<double>() - first_end_s, o.ask_cooldown_s) << "not inside the cooldown";
  // Deferred once when it was estimated (a later re-estimation of the selected route, its
  // frontier vanished, may ask about the stretch again).
  int deferred_then = 0;
  for (const auto& d : events_of(log, "question-deferred")) deferred_then += d["t"] == e["t"];
  EXPECT_EQ(deferred_then, 1);
  const std::pair<double, RobotQuestion>* about = nullptr;
  for (const auto& q : asked)
    if (q.second.about_from_s == e["from_s"].get<double>() &&
        q.second.about_to_s == e["to_s"].get<double>())
      about = &q;
  ASSERT_NE(about, nullptr) << asked.size() << " questions";
  EXPECT_GE(about->first - first_end_s, o.ask_cooldown_s - 1e-6);
}

TEST(RobotAgent, OracleMarksThePersonsDesks) {
  const Scene s = room();
  RenderSensors sensors(s, 9);
  EventLog log;
  RobotAgent robot(s.robot_start, robot::Condition::kOracle, RobotOptions{}, 9, &log);
  const Desk& d1 = *s.find_desk(1);
  const Desk& d2 = *s.find_desk(2);
  auto outline = [](const Desk& d) {
    const auto c = d.corners();
    return std::vector<Eigen::Vector2d>(c.begin(), c.end());
  };
  for (int k = 0; k < 20; ++k) {
    const double t = 0.1 * k;
    (void)robot.step(t, 0.1, sensors);
    OracleFeed feed;
    feed.person_m = {8.0, 1.0};
    feed.searched_desk_outlines = {outline(d1)};
    feed.next_desk_outline = outline(d2);
    robot.oracle(feed, t);
    EXPECT_FALSE(robot.want_to_ask(t).has_value());
  }
  const mapping::LabelMap& map = robot.label_map();
  const geometry::Grid2& g = map.grid();
  auto flagged = [&](const Desk& d, std::uint8_t flag) {
    std::size_t n = 0, all = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      if (!inside(d, g.center_of(g.cell_at(i)))) continue;
      ++all;
      n += (map.coverage_layer()[i] & flag) ? 1 : 0;
    }
    return std::pair<std::size_t, std::size_t>{n, all};
  };
  const auto [searched, cells1] = flagged(d1, mapping::kSearchedByPerson);
  EXPECT_GT(cells1, 250u);
  EXPECT_GE(searched, cells1 * 95 / 100);
  const auto [predicted, cells2] = flagged(d2, mapping::kPredictedForPerson);
  EXPECT_GT(cells2, 250u);
  EXPECT_GE(predicted, cells2 * 95 / 100);
  EXPECT_EQ(flagged(d2, mapping::kSearchedByPerson).first, 0u);
  EXPECT_EQ(map.count(mapping::kSearchedByPerson), searched);
  EXPECT_TRUE(events_of(log, "question-planned").empty());
}

// Desk 1 seen from a fixed camera whose image border runs through the desk: detected, not searched.
struct HalfSeenDesk {
  Scene scene = room();
  EventLog log;
  std::unique_ptr<RobotAgent> robot;
  int desk_id = 0;  // the robot's id of desk 1
};

std::unique_ptr<HalfSeenDesk> half_seen_desk(robot::Condition condition) {
  auto h = std::make_unique<HalfSeenDesk>();
  h->scene.targets.fixed.clear();
  h->scene.targets.count = 0;
  RenderSensors sensors(h->scene, 3);
  const Desk& d = *h->scene.find_desk(1);
  Eigen::Isometry3d cam = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  cam.linear() = r;
  cam.translation() = Eigen::Vector3d(d.center.x() + 0.99, d.center.y(), 2.5);
  sensors.fixed_camera = cam;
  h->robot =
      std::make_unique<RobotAgent>(h->scene.robot_start, condition, RobotOptions{}, 3, &h->log);
  for (int k = 0; k < 60; ++k) (void)h->robot->step(0.1 * k, 0.1, sensors);
  for (const auto& desk : h->robot->desks()) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& p : desk.polygon) c += p;
    if (inside(d, c / static_cast<double>(desk.polygon.size()))) h->desk_id = desk.id;
  }
  return h;
}

// half_seen_desk in human_only, then the person north of desk 1 asks "Have you searched there?"
// toward it at 6 s: answered No, the desk is left to the person (left_to_person).
std::unique_ptr<HalfSeenDesk> half_seen_desk_left_to_person(bool& left_to_person) {
  auto h = half_seen_desk(robot::Condition::kHumanOnly);
  left_to_person = false;
  if (h->desk_id == 0) return h;
  const Desk& d1 = *h->scene.find_desk(1);
  const Eigen::Vector2d person(2.6, 3.6);
  const RobotReply no = h->robot->answer(
      reasoning::HaveYouSearchedThere{geometry::bearing(person, d1.center)}, person, 6.0);
  left_to_person = no.answer.kind == reasoning::RobotAnswer::Kind::kNo &&
                   events_of(h->log, "person-intention").size() == 1;
  return h;
}

TEST(RobotAgent, PersonsQuestionAnsweredNoLeavesThePointedDeskToThePerson) {
  auto h = half_seen_desk(robot::Condition::kHumanOnly);
  ASSERT_NE(h->desk_id, 0);
  RobotAgent& robot = *h->robot;
  const Desk& d1 = *h->scene.find_desk(1);
  const Eigen::Vector2d person(2.6, 3.6);  // north of desk 1, in free space
  const std::size_t sightings = robot.counters().person_sightings;
  // Toward the wall above the person: No, and no desk lies within the 20 degree margin.
  const RobotReply wall =
      robot.answer(reasoning::HaveYouSearchedThere{geometry::kPi / 2}, person, 6.0);
  EXPECT_EQ(wall.answer.kind, reasoning::RobotAnswer::Kind::kNo);
  EXPECT_TRUE(events_of(h->log, "person-intention").empty());
  // Toward desk 1, not searched by the robot: No, so the person goes there; the robot leaves it.
  const RobotReply no = robot.answer(
      reasoning::HaveYouSearchedThere{geometry::bearing(person, d1.center) + 0.2}, person, 6.5);
  EXPECT_EQ(no.answer.kind, reasoning::RobotAnswer::Kind::kNo);
  const auto told = events_of(h->log, "person-intention");
  ASSERT_EQ(told.size(), 1u);
  EXPECT_EQ(told[0]["desk"].get<int>(), h->desk_id);
  // The person was seen at each question (the robot turns to whoever calls it).
  EXPECT_EQ(robot.counters().person_sightings, sightings + 2);
  const mapping::LabelMap& map = robot.label_map();
  std::size_t cells = 0, flagged = 0;
  for (std::size_t i = 0; i < map.desk_ids().size(); ++i) {
    if (static_cast<int>(map.desk_ids()[i]) != h->desk_id) continue;
    ++cells;
    flagged += (map.coverage_layer()[i] & mapping::kSearchedByPerson) ? 1 : 0;
  }
  EXPECT_GT(cells, 50u);
  EXPECT_GE(flagged, cells * 95 / 100);
}

TEST(RobotAgent, QuestionCooldownCountsFromTheEndOfTheDialogue) {
  // The person stands in front of the robot all the time; every dialogue lasts 15 s.
  const Scene s = room();
  RenderSensors sensors(s, 5);
  sensors.person_ahead = [](double) { return true; };
  EventLog log;
  RobotOptions o;
  o.told_intention_max_s = 0.0;  // no answer holds: every prediction may be asked about again
  RobotAgent robot(s.robot_start, robot::Condition::kRobotOnly, o, 5, &log);
  std::vector<double> asked_s;
  std::optional<RobotQuestion> talking;
  double talk_end_s = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const double t = 0.1 * k;
    if (talking && t + 1e-9 >= talk_end_s) {
      robot.set_talking(false);
      robot.dialogue_ended(t);
      robot.hear(*talking, reasoning::Answer{reasoning::PointedDirection{0.0}}, t);
      talking.reset();
    }
    (void)robot.step(t, 0.1, sensors);
    if (talking) continue;
    if (auto q = robot.want_to_ask(t)) {
      asked_s.push_back(t);
      robot.set_talking(true);
      talking = q;
      talk_end_s = t + 15.0;
    }
  }
  ASSERT_GE(asked_s.size(), 2u);
  for (std::size_t i = 1; i < asked_s.size(); ++i)
    EXPECT_GE(asked_s[i] - (asked_s[i - 1] + 15.0), o.ask_cooldown_s - 1e-6) << i;
}

// A camera straight above desk 1 (the whole top in view) and one at head height looking along
// the desk's west side, tilted up so that no desk top is in view but the person's body is.
Eigen::Isometry3d above_desk_1(const Scene& s) {
  const Desk& d = *s.find_desk(1);
  Eigen::Isometry3d cam = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  cam.linear() = r;
  cam.translation() = Eigen::Vector3d(d.center.x(), d.center.y(), 2.5);
  return cam;
}

Eigen::Isometry3d looking_south_up() {
  return camera_pose(geometry::Pose2{1.3, 4.2, -geometry::kPi / 2}, 0.0, 0.45, HeadOptions{});
}

// The robot's id of the detected desk whose centre lies on desk 1, and the share of its LabelMap
// cells flagged searched by the person.
std::pair<int, double> desk_1_person_share(const Scene& s, RobotAgent& robot) {
  const Desk& d1 = *s.find_desk(1);
  int id = 0;
  for (const auto& desk : robot.desks()) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& p : desk.polygon) c += p;
    if (inside(d1, c / static_cast<double>(desk.polygon.size()))) id = desk.id;
  }
  const mapping::LabelMap& map = robot.label_map();
  std::size_t cells = 0, flagged = 0;
  for (std::size_t i = 0; i < map.desk_ids().size(); ++i) {
    if (id == 0 || static_cast<int>(map.desk_ids()[i]) != id) continue;
    ++cells;
    flagged += (map.coverage_layer()[i] & mapping::kSearchedByPerson) ? 1 : 0;
  }
  return {id, cells > 0 ? static_cast<double>(flagged) / static_cast<double>(cells) : 0.0};
}

TEST(RobotAgent, StaySeenBeforeItsDeskWasDetectedCountsOnceItIs) {
  // 0-5 s: the person stands 0.7 m west of desk 1, seen by a camera that sees no desk top.
  // 5-8 s: the camera looks down on desk 1 (detected now), the person is gone. 8-9 s: the person
  // is seen again, far from any desk.
  Scene s = room();
  s.targets.fixed.clear();
  s.targets.count = 0;
  RenderSensors sensors(s, 4);
  sensors.person_at = [](double t) -> std::optional<Eigen::Vector2d> {
    if (t < 5.0) return Eigen::Vector2d(1.3, 1.2);
    if (t >= 8.0) return Eigen::Vector2d(1.3, 3.3);
    return std::nullopt;
  };
  const Eigen::Isometry3d above = above_desk_1(s);
  sensors.camera_at = [above](double t) {
    return t >= 5.0 && t < 8.0 ? above : looking_south_up();
  };
  EventLog log;
  RobotAgent robot(s.robot_start, robot::Condition::kNone, RobotOptions{}, 4, &log);
  std::optional<int> desks_at_5s;
  for (int k = 0; k < 90; ++k) {
    const double t = 0.1 * k;
    if (std::abs(t - 5.0) < 1e-9) desks_at_5s = static_cast<int>(robot.desks().size());
    (void)robot.step(t, 0.1, sensors);
  }
  ASSERT_EQ(desks_at_5s, 0) << "the first camera must not see desk 1";
  const auto [id, share] = desk_1_person_share(s, robot);
  ASSERT_NE(id, 0);
  const auto seen = events_of(log, "person-seen-searching");
  ASSERT_EQ(seen.size(), 1u) << log.text();
  EXPECT_EQ(seen[0]["desk"].get<int>(), id);
  EXPECT_GE(seen[0]["t"].get<double>(), 8.0);  // known at the next sighting
  EXPECT_LT(seen[0]["stay_to_s"].get<double>(), 5.0);
  EXPECT_GE(seen[0]["stay_s"].get<double>(), RobotOptions{}.observed_search_min_s);
  EXPECT_GE(share, 0.95);
}

TEST(RobotAgent, StandingStillToTalkIsNoSearch) {
  // 0-3 s: desk 1 seen from above (detected). 3-9 s: the person stands 0.7 m west of it, talking
  // with the robot; 9-13 s: it stays there, not talking: only then is it seen searching.
  Scene s = room();
  s.targets.fixed.clear();
  s.targets.count = 0;
  RenderSensors sensors(s, 4);
  sensors.person_at = [](double t) -> std::optional<Eigen::Vector2d> {
    if (t < 3.0) return std::nullopt;
    return Eigen::Vector2d(1.3, 1.2);
  };
  const Eigen::Isometry3d above = above_desk_1(s);
  sensors.camera_at = [above](double t) { return t < 3.0 ? above : looking_south_up(); };
  EventLog log;
  RobotAgent robot(s.robot_start, robot::Condition::kNone, RobotOptions{}, 4, &log);
  for (int k = 0; k < 130; ++k) {
    const double t = 0.1 * k;
    robot.set_talking(t >= 3.0 && t < 9.0);
    (void)robot.step(t, 0.1, sensors);
    if (std::abs(t - 9.0) < 1e-9) {
      EXPECT_TRUE(events_of(log, "person-seen-searching").empty())
          << "seen searching while talking";
    }
  }
  const auto [id, share] = desk_1_person_share(s, robot);
  ASSERT_NE(id, 0);
  const auto seen = events_of(log, "person-seen-searching");
  ASSERT_EQ(seen.size(), 1u) << log.text();
  EXPECT_EQ(seen[0]["desk"].get<int>(), id);
  EXPECT_GE(seen[0]["stay_from_s"].get<double>(), 9.0);
  EXPECT_GE(share, 0.95);
}

TEST(RobotAgent, DeskLeftToThePersonStaysLeftWhenItsOutlineGrows) {
  // Desk 1 half seen (the image border cuts it); the person's "Have you searched there?" toward
  // it, answered No, leaves it to the person. Then the whole desk comes into view: its outline
  // grows, and the grown outline is the person's too (seen at the next sighting), not only the
  // half that was marked.
  bool left = false;
  auto h = half_seen_desk_left_to_person(left);
  ASSERT_NE(h->desk_id, 0);
  ASSERT_TRUE(left);
  RobotAgent& robot = *h->robot;
  const double half_cells = [&] {
    std::size_t n = 0;
    for (const auto id : robot.label_map().desk_ids()) n += static_cast<int>(id) == h->desk_id;
    return static_cast<double>(n);
  }();
  RenderSensors sensors(h->scene, 3);
  const Eigen::Isometry3d above = above_desk_1(h->scene);
  sensors.camera_at = [above](double t) { return t < 9.0 ? above : looking_south_up(); };
  sensors.person_at = [](double t) -> std::optional<Eigen::Vector2d> {
    if (t >= 9.0) return Eigen::Vector2d(1.3, 3.3);
    return std::nullopt;
  };
  for (int k = 61; k < 100; ++k) (void)robot.step(0.1 * k, 0.1, sensors);
  const auto [id, share] = desk_1_person_share(h->scene, robot);
  ASSERT_EQ(id, h->desk_id);
  std::size_t cells = 0;
  for (const auto i : robot.label_map().desk_ids()) cells += static_cast<int>(i) == id;
  EXPECT_GT(static_cast<double>(cells), 1.5 * half_cells) << "the outline did not grow";
  EXPECT_GE(share, 0.95);
}

TEST(RobotAgent, DeskHeldAsThePersonsIsNotReportedWhenItsGrownOutlineIsCovered) {
  // Desk 1 half seen, left to the person (its "Have you searched there?" answered No). Then the
  // camera looks down on the whole desk with nobody in view: the outline grows and passes the
  // searched fraction in the same frame, before a sighting marks the grown outline again. The
  // robot holds the desk as the person's, so the coverage is no search of its own.
  bool left = false;
  auto h = half_seen_desk_left_to_person(left);
  ASSERT_NE(h->desk_id, 0);
  ASSERT_TRUE(left);
  RobotAgent& robot = *h->robot;
  RenderSensors sensors(h->scene, 3);
  sensors.fixed_camera = above_desk_1(h->scene);
  std::vector<RobotSearchedDesk> searched;
  for (int k = 61; k < 90; ++k) {
    const RobotStepResult r = robot.step(0.1 * k, 0.1, sensors);
    searched.insert(searched.end(), r.searched_desks.begin(), r.searched_desks.end());
  }
  const Desk& d1 = *h->scene.find_desk(1);
  for (const auto& sd : searched) EXPECT_FALSE(inside(d1, sd.centre_m)) << sd.robot_desk_id;
  bool covered = false;
  for (const auto& e : events_of(h->log, "desk-covered"))
    if (e["desk"] == h->desk_id) covered = true;
  EXPECT_TRUE(covered) << "the desk top was never covered";
}

TEST(RobotAgent, PredictsFromTheLastSightingWhileThePersonIsUnseen) {
  // thesis 3.3.2: the person is in view for the first second only. The robot keeps predicting
  // from that sighting, every robot.unseen_prediction_interval_s (here 3 s; 2 s in view), with the
  // elapsed time added, and asks nothing about those predictions (a question would send it to
  // where the person was).
  const Scene s = room();
  RenderSensors sensors(s, 5);
  sensors.person_ahead = [](double t) { return t < 1.0; };
  EventLog log;
  RobotOptions options;
  options.unseen_prediction_interval_s = 3.0;
  RobotAgent robot(s.robot_start, robot::Condition::kRobotOnly, options, 5, &log);
  for (int k = 0; k < 200; ++k) {
    const double t = 0.1 * k;
    (void)robot.step(t, 0.1, sensors);
    if (auto q = robot.want_to_ask(t)) robot.hear(*q, reasoning::Answer{reasoning::No{}}, t);
  }
  const auto seen = events_of(log, "person-seen");
  ASSERT_FALSE(seen.empty());
  std::vector<double> unseen_at;
  double last_t = -1e9;
  for (const auto& p : events_of(log, "prediction")) {
    const double t = p["t"].get<double>();
    EXPECT_GE(t - last_t, 2.0 - 1e-6);
    const double gap_s = t - last_t;
    last_t = t;
    if (t < 1.5) continue;
    EXPECT_GE(gap_s, 3.0 - 1e-6) << p.dump();
    unseen_at.push_back(t);
    // The last sighting was within the first second.
    EXPECT_GT(p["unseen_s"].get<double>(), t - 1.0 - 1e-9) << p.dump();
    EXPECT_LE(p["unseen_s"].get<double>(), t + 1e-9) << p.dump();
    if (p["candidates"].size() > 1) {
      EXPECT_EQ(p["question_decision"]["rule"], "person-unseen");
    }
  }
  EXPECT_GE(unseen_at.size(), 5u);
  for (const auto& q : events_of(log, "question-planned")) {
    if (q["about"] == "prediction") {
      EXPECT_LT(q["t"].get<double>(), 1.5) << q.dump();
    }
  }
}

// thesis 4.2, 4.3.1, 4.3.3: the person calls from where it stands (3.5, 3.8), 2.8 m from the
// robot's start, after 2 s of mapping; the person stands there all along.
struct CallRun {
  Scene scene = room();
  EventLog log;
  std::unique_ptr<RobotAgent> robot;
  std::vector<double> distances_m;  // robot to person, each step after the call
  std::vector<robot::RobotActivity> activities;
  double called_s = 2.0;
  double end_s = 0.0;
};
constexpr double kCallerX = 3.5, kCallerY = 3.8;

std::unique_ptr<CallRun> call_run(robot::Condition condition, RobotOptions options,
                                  const Eigen::Vector2d& caller = {kCallerX, kCallerY}) {
  auto r = std::make_unique<CallRun>();
  RenderSensors sensors(r->scene, 6);
  sensors.person_at = [caller](double) -> std::optional<Eigen::Vector2d> { return caller; };
  r->robot = std::make_unique<RobotAgent>(r->scene.robot_start, condition, options, 6, &r->log);
  for (int k = 0; k < 600; ++k) {
    const double t = 0.1 * k;
    r->end_s = t;
    if (std::abs(t - r->called_s) < 1e-9) r->robot->called(caller, t);
    (void)r->robot->step(t, 0.1, sensors);
    if (t >= r->called_s) {
      r->distances_m.push_back((r->robot->pose().position() - caller).norm());
      r->activities.push_back(r->robot->activity());
    }
    const robot::CallState st = r->robot->call_state();
    if (st == robot::CallState::kFacing || st == robot::CallState::kGaveUp) break;
  }
  return r;
}

TEST(RobotAgent, ComesWhenCalledAndFacesThePerson) {
  const auto r = call_run(robot::Condition::kHumanOnly, RobotOptions{});
  RobotAgent& robot = *r->robot;
  ASSERT_EQ(robot.call_state(), robot::CallState::kFacing) << r->log.text();
  const auto answered = events_of(r->log, "call-answered");
  ASSERT_EQ(answered.size(), 1u);
  EXPECT_EQ(answered[0]["text"], "Is there anything I can help?");
  EXPECT_NEAR(answered[0]["t"].get<double>(), r->called_s, 1e-9);
  // It came: the distance shrank from 2.8 m to within the conversational distance, never growing
  // by more than the path's bends allow, and it was approaching the person all along.
  ASSERT_GE(r->distances_m.size(), 2u);
  const double start_m =
      std::hypot(kCallerX - r->scene.robot_start.x, kCallerY - r->scene.robot_start.y);
  EXPECT_LE(r->distances_m.back(), robot.options().ask_distance_m);
  EXPECT_LT(r->distances_m.back(), start_m - 0.5);
  for (const double d : r->distances_m) EXPECT_LE(d, start_m + 0.05);
  for (const auto a : r->activities) EXPECT_EQ(a, robot::RobotActivity::kApproachingPerson);
  // Facing the person: the base's yaw is the bearing to it.
  const Eigen::Vector2d to = Eigen::Vector2d(kCallerX, kCallerY) - robot.pose().position();
  EXPECT_LT(std::abs(geometry::angle_difference(std::atan2(to.y(), to.x()), robot.pose().yaw)),
            0.02);
  const auto reached = events_of(r->log, "caller-reached");
  ASSERT_EQ(reached.size(), 1u);
  EXPECT_NEAR(reached[0]["approach_s"].get<double>(), r->end_s - r->called_s, 1e-9);
  // The person's question ends the call; the robot stood still meanwhile.
  const geometry::Pose2 before = robot.pose();
  RenderSensors sensors(r->scene, 6);
  (void)robot.step(r->end_s + 0.1, 0.1, sensors);
  EXPECT_EQ(robot.pose().x, before.x);
  EXPECT_EQ(robot.pose().yaw, before.yaw);
  (void)robot.answer(reasoning::WhereHaveYouSearched{}, {kCallerX, kCallerY}, r->end_s + 0.2);
  EXPECT_EQ(robot.call_state(), robot::CallState::kNone);
  // The waiting person was no search: no stay near a desk from the call on.
  for (const auto& e : events_of(r->log, "person-seen-searching"))
    EXPECT_LT(e["stay_to_s"].get<double>(), r->called_s) << e.dump();
}

TEST(RobotAgent, CallIgnoredWhereThePersonMayNotAsk) {
  for (const auto c : {robot::Condition::kNone, robot::Condition::kRobotOnly}) {
    const auto r = call_run(c, RobotOptions{});
    EXPECT_EQ(r->robot->call_state(), robot::CallState::kNone);
    EXPECT_TRUE(events_of(r->log, "call-answered").empty()) << robot::to_string(c);
    EXPECT_TRUE(events_of(r->log, "caller-reached").empty()) << robot::to_string(c);
    // In robot_only the robot walks to the person to ask its own questions; in none never.
    if (c == robot::Condition::kNone)
      for (const auto a : r->activities) EXPECT_NE(a, robot::RobotActivity::kApproachingPerson);
  }
}

TEST(RobotAgent, GivesUpComingAfterTheApproachTimeout) {
  // The person calls from the other room (7.5, 4.3): more than 2 s away at 0.3 m/s.
  RobotOptions o;
  o.approach_timeout_s = 2.0;
  const auto r = call_run(robot::Condition::kBidirectional, o, {7.5, 4.3});
  ASSERT_EQ(r->robot->call_state(), robot::CallState::kGaveUp) << r->log.text();
  const auto gave_up = events_of(r->log, "call-given-up");
  ASSERT_EQ(gave_up.size(), 1u);
  EXPECT_GT(gave_up[0]["t"].get<double>() - r->called_s, o.approach_timeout_s);
  EXPECT_LE(gave_up[0]["t"].get<double>() - r->called_s, o.approach_timeout_s + 0.1 + 1e-9);
  EXPECT_GT(r->distances_m.back(), r->robot->options().ask_distance_m);
  EXPECT_TRUE(events_of(r->log, "caller-reached").empty());
}

TEST(RobotAgent, ReestimatesARouteWhoseFrontierVanished) {
  // thesis 3.3.1 (end): the person is in view for the first second and back after 14 s; the robot
  // asks about the stretch and the answer selects a route through the unknown ("Did you search
  // here?" Yes about a candidate through a frontier, else No; open questions pointing +x, toward
  // the door). The closed two-room scene is explored to the end, so every frontier vanishes: the
  // kept route is estimated again, and its result settled.
  const Scene s = room();
  RenderSensors sensors(s, 5);
  sensors.person_ahead = [](double t) { return t < 1.0 || (t >= 15.0 && t < 16.0); };
  EventLog log;
  RobotOptions o;
  o.ask_cooldown_s = 5.0;
  RobotAgent robot(s.robot_start, robot::Condition::kRobotOnly, o, 5, &log);
  for (int k = 0; k < 3000; ++k) {
    const double t = 0.1 * k;
    (void)robot.step(t, 0.1, sensors);
    if (auto q = robot.want_to_ask(t)) {
      reasoning::Answer a = reasoning::PointedDirection{0.0};
      if (const auto* h = std::get_if<reasoning::DidYouSearchHere>(&q->question)) {
        const auto asked = events_of(log, "question").back();
        bool through = false;
        for (const auto& stop : asked["candidates"][h->candidate]["stops"])
          through = through || stop.get<std::string>().rfind("frontier", 0) == 0;
        a = through ? reasoning::Answer{reasoning::Yes{}} : reasoning::Answer{reasoning::No{}};
      }
      robot.hear(*q, a, t);
    }
    if (!events_of(log, "re-estimation").empty()) break;
  }
  // The route the answer selected, with a passage.
  std::optional<nlohmann::json> selected;
  for (const auto& a : events_of(log, "answer"))
    if (a.contains("selected_stops") &&
        a["question"]["about_from_s"] != a["question"]["about_to_s"])
      selected = a;
  ASSERT_TRUE(selected.has_value()) << "no estimation answer selected a route";
  const auto re = events_of(log, "re-estimation");
  ASSERT_EQ(re.size(), 1u) << "no frontier of the kept route vanished";
  const auto& e = re[0];
  RecordProperty("re_estimation", e.dump());
  EXPECT_EQ(e["from_s"], selected->at("question")["about_from_s"]);
  EXPECT_EQ(e["to_s"], selected->at("question")["about_to_s"]);
  EXPECT_EQ(e["stored"][0]["stops"], selected->at("selected_stops"));
  // The vanished frontier is one the route went through, and no current one.
  const std::string vanished = "frontier " + std::to_string(e["vanished_frontier"].get<int>());
  bool on_route = false;
  for (const auto& stop : e["stored"][0]["stops"]) on_route = on_route || stop == vanished;
  EXPECT_TRUE(on_route) << e.dump();
  // thesis 3.3.1: the stay is the elapsed time; each spliced route is the stored one's travel
  // plus its sub-route's, against the stretch's elapsed time.
  ASSERT_TRUE(e.contains("elapsed_s")) << e.dump();
  EXPECT_NEAR(e["elapsed_s"].get<double>(), e["stored"][0]["stay_time_s"].get<double>(), 1e-9);
  EXPECT_EQ(e["sub_destination"], vanished);
  ASSERT_EQ(e["candidates"].size(), e["sub_candidates"].size());
  const double elapsed =
      e["stored"][0]["travel_time_s"].get<double>() + e["stored"][0]["stay_time_s"].get<double>();
  for (std::size_t k = 0; k < e["candidates"].size(); ++k) {
    const double travel = e["stored"][0]["travel_time_s"].get<double>() +
                          e["sub_candidates"][k]["travel_time_s"].get<double>();
    EXPECT_NEAR(e["candidates"][k]["travel_time_s"].get<double>(), travel, 1e-9);
    EXPECT_NEAR(e["candidates"][k]["deviation_s"].get<double>(), std::abs(elapsed - travel), 1e-9);
  }
  // Settled as an estimation is: one route written, or the desks on all of them held.
  if (e["candidates"].size() == 1) {
    EXPECT_TRUE(e.contains("written")) << e.dump();
  } else if (e["candidates"].size() > 1) {
    EXPECT_TRUE(e.contains("common_desks")) << e.dump();
  }
}

TEST(RobotAgent, SameSeedSameLog) {
  auto run = [](std::uint64_t seed) {
    const Scene s = room();
    RenderSensors sensors(s, seed);
    EventLog log;
    RobotAgent robot(s.robot_start, robot::Condition::kRobotOnly, RobotOptions{},
                     coseek::derive_seed(seed, "robot"), &log);
    for (int k = 0; k < 250; ++k) (void)robot.step(0.1 * k, 0.1, sensors);
    return log.text() + std::to_string(robot.pose().x) + " " + std::to_string(robot.pose().y);
  };
  const std::string a = run(11), b = run(11);
  EXPECT_GT(a.size(), 100u);
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace coseek::sim
