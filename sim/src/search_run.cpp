// The search run's world loop (issue F): the true scene, the sensors rendered from it, the
// simulated person and the robot agent on one fixed time step, the dialogue between them, and the
// truth-side bookkeeping of searches, finds and distances (thesis 5.3).

#include "coseek/sim/search_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <utility>

#include <nlohmann/json.hpp>

#include "coseek/geometry/pointing.hpp"
#include "coseek/geometry/random.hpp"
#include "coseek/mapping/occupancy_grid.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/sensors.hpp"
#include "coseek/sim/tour.hpp"

namespace coseek::sim {
namespace {

using Clock = std::chrono::steady_clock;
using json = nlohmann::ordered_json;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Rounds for readable, stable logs (1 mm, 1 ms).
double r3(double v) { return std::round(v * 1000.0) / 1000.0; }

std::vector<Eigen::Vector2d> outline(const Desk& d) {
  const auto c = d.corners();
  return {c.begin(), c.end()};
}

// The robot's sensors: the renderer over the true scene, with the person placed where it stands.
class WorldSensors final : public RobotSensors {
 public:
  WorldSensors(const ScenePrimitives& primitives, const HeadOptions& head, std::uint64_t seed)
      : renderer_(primitives),
        head_(head),
        laser_rng_(geometry::derive_seed(seed, "sensors-laser")),
        camera_rng_(geometry::derive_seed(seed, "sensors-camera")) {}

  void place_person(const Eigen::Vector2d& p) {
    if (placed_ && (p - person_).squaredNorm() < 1e-12) return;
    person_ = p;
    placed_ = true;
    dirty_ = true;
  }

  mapping::LaserScan scan(const geometry::Pose2& base, double time_s) override {
    const auto t0 = Clock::now();
    sync();
    mapping::LaserScan s = renderer_.scan(base, time_s, laser_rng_);
    laser_s_ += seconds_since(t0);
    return s;
  }

  const perception::RgbdFrame& rgbd(const geometry::Pose2& base, double pan_rad, double tilt_rad,
                                    double time_s) override {
    const auto t0 = Clock::now();
    sync();
    renderer_.render_rgbd(camera_pose(base, pan_rad, tilt_rad, head_), time_s, camera_rng_, frame_);
    render_s_ += seconds_since(t0);
    return frame_;
  }

  [[nodiscard]] double laser_s() const { return laser_s_; }
  [[nodiscard]] double render_s() const { return render_s_; }

 private:
  void sync() {
    if (!dirty_) return;
    renderer_.set_person(person_);
    dirty_ = false;
  }

  Renderer renderer_;
  HeadOptions head_;
  geometry::Rng laser_rng_;
  geometry::Rng camera_rng_;
  perception::RgbdFrame frame_;
  Eigen::Vector2d person_ = Eigen::Vector2d::Zero();
  bool placed_ = false;
  bool dirty_ = false;
  double laser_s_ = 0.0;
  double render_s_ = 0.0;
};

// The true desk the camera's optical axis meets at its top height within `max_range_m`.
std::optional<int> desk_in_view(const Scene& scene, const geometry::Pose2& base, double pan,
                                double tilt, const HeadOptions& head, double max_range_m) {
  const Eigen::Isometry3d cam = camera_pose(base, pan, tilt, head);
  const Eigen::Vector3d origin = cam.translation();
  const Eigen::Vector3d dir = cam.linear().col(2);  // optical axis (z forward)
  std::optional<int> best;
  double best_t = max_range_m;
  for (const Desk& d : scene.desks) {
    if (dir.z() > -1e-6) continue;
    const double t = (d.top_height_m - origin.z()) / dir.z();
    if (t <= 0.0 || t > best_t) continue;
    const Eigen::Vector3d hit = origin + t * dir;
    if (geometry::point_polygon_distance(d.corners(), hit.head<2>()) > 0.1) continue;
    best = d.id;
    best_t = t;
  }
  return best;
}

// Talk duration: log-normal with the given mean.
double draw_talk_s(geometry::Rng& rng, double mean_s, const DialogueTimingOptions& o) {
  const double mu = std::log(std::max(mean_s, 1e-3)) - 0.5 * o.sigma_log * o.sigma_log;
  return std::max(o.minimum_s, std::exp(mu + o.sigma_log * geometry::standard_normal(rng)));
}

json question_json(const reasoning::Question& q) {
  json j;
  j["text"] = reasoning::text_of(q);
  if (const auto* h = std::get_if<reasoning::DidYouSearchHere>(&q)) {
    j["candidate"] = h->candidate;
    j["point"] = {r3(h->point_m.x()), r3(h->point_m.y())};
  }
  return j;
}

json answer_json(const reasoning::Answer& a) {
  json j;
  j["text"] = reasoning::text_of(a);
  if (const auto* p = std::get_if<reasoning::PointedDirection>(&a)) j["yaw_rad"] = r3(p->yaw_rad);
  return j;
}

const char* person_question_text(const reasoning::PersonQuestion& q) {
  if (std::holds_alternative<reasoning::WhereWillYouSearch>(q)) return "Where will you search?";
  if (std::holds_alternative<reasoning::WhereHaveYouSearched>(q)) return "Where have you searched?";
  return "Have you searched there?";
}

// Truth-side free floor (cells of the robot grid resolution reachable from the robot start), for
// the map coverage figure.
struct FloorTruth {
  std::vector<Eigen::Vector2d> cells;  // centres of reachable free cells
};

FloorTruth floor_truth(const Scene& scene, double resolution_m) {
  NavigationOptions nav;
  nav.resolution_m = resolution_m;
  nav.robot_radius_m = 0.0;
  const NavigationGrid g = build_navigation_grid(scene, nav);
  FloorTruth t;
  for (std::size_t i = 0; i < g.grid.size(); ++i) {
    if (g.reachable[i]) t.cells.push_back(g.grid.center_of(g.grid.cell_at(i)));
  }
  return t;
}

double map_coverage(const FloorTruth& truth, const mapping::OccupancyGrid& grid) {
  if (truth.cells.empty()) return 0.0;
  std::size_t known = 0;
  for (const Eigen::Vector2d& p : truth.cells) {
    const auto c = grid.grid().cell_in_grid(p);
    if (c && grid.state(*c) != mapping::CellState::kUnknown) ++known;
  }
  return static_cast<double>(known) / static_cast<double>(truth.cells.size());
}

enum class Searcher { kRobot, kPerson };

struct DialogueState {
  bool robot_asks = true;
  double start_s = 0.0;
  double end_s = 0.0;
  double approach_s = 0.0;
  RobotQuestion robot_question;
  reasoning::Answer answer;
  reasoning::PersonQuestion person_question;
  RobotReply reply;
};

}  // namespace

RunResult run_search(const Scene& scene, const RunOptions& options, const RunProgress& progress,
                     std::unique_ptr<RobotAgent>* robot_out) {
  const auto wall0 = Clock::now();
  RunResult result;
  RunMetrics& m = result.metrics;
  m.scene = scene.name;
  m.condition = options.condition;
  m.seed = options.seed;
  const double dt = options.dt_s;

  result.targets = place_targets(scene, geometry::derive_seed(options.seed, "targets"));
  m.targets = static_cast<int>(result.targets.size());
  const ScenePrimitives primitives = build_primitives(scene, result.targets);
  EventLog& log = result.events;

  const HeadOptions head;
  WorldSensors sensors(primitives, head, options.seed);
  SimulatedPerson person(scene, result.targets, options.person,
                         geometry::derive_seed(options.seed, "person"), &log);
  auto robot = std::make_unique<RobotAgent>(scene.robot_start, options.condition, options.robot,
                                            geometry::derive_seed(options.seed, "robot"), &log);
  geometry::Rng dialogue_rng(geometry::derive_seed(options.seed, "dialogue"));
  const FloorTruth floor = floor_truth(scene, options.robot.grid_resolution_m);

  {
    json j;
    j["scene"] = scene.name;
    j["condition"] = to_string(options.condition);
    j["seed"] = options.seed;
    json targets = json::array();
    for (const Target& t : result.targets) {
      targets.push_back({{"desk", t.desk_id}, {"x", r3(t.center.x())}, {"y", r3(t.center.y())}});
    }
    j["targets"] = targets;
    log.add(0.0, "world", "run-start", j.dump());
  }

  std::vector<bool> found(result.targets.size(), false);
  std::size_t found_count = 0;
  std::map<int, int> searches_of_desk;  // true desk id -> searches so far (either agent)
  // `chosen`: a robot search of the desk it chose to look at (RobotSearchedDesk).
  const auto record_search = [&](double t, Searcher who, int desk, bool chosen = false) {
    const bool duplicate = searches_of_desk[desk] > 0;
    ++searches_of_desk[desk];
    const bool by_robot = who == Searcher::kRobot;
    (by_robot ? m.desk_searches_robot : m.desk_searches_person)++;
    if (by_robot && chosen) ++m.desk_searches_robot_chosen;
    (by_robot ? result.robot_searched_desks : result.person_searched_desks).push_back(desk);
    if (duplicate) {
      ++m.duplicate_searches;
      (by_robot ? m.duplicate_searches_robot : m.duplicate_searches_person)++;
      if (by_robot && chosen) ++m.duplicate_searches_robot_chosen;
      result.duplicate_desks.push_back(desk);
    }
    json j;
    j["by"] = by_robot ? "robot" : "person";
    j["desk"] = desk;
    j["duplicate"] = duplicate;
    if (by_robot) j["chosen"] = chosen;
    log.add(r3(t), "world", "desk-searched", j.dump());
  };
  const auto record_find = [&](double t, Searcher who, std::size_t index) {
    if (found[index]) return;
    found[index] = true;
    ++found_count;
    const bool by_robot = who == Searcher::kRobot;
    (by_robot ? m.targets_found_robot : m.targets_found_person)++;
    const Target& target = result.targets[index];
    json j;
    j["by"] = by_robot ? "robot" : "person";
    j["target"] = index;
    j["desk"] = target.desk_id;
    log.add(r3(t), "world", "target-found", j.dump());
    person.told_target_found(index, t);
    robot->told_target_found(target.center, t);
  };

  // The true desk a robot-searched desk is: the one containing its centre, else the nearest
  // within 0.5 m of its top.
  const auto true_desk_of = [&](const Eigen::Vector2d& centre) -> std::optional<int> {
    std::optional<int> best;
    double best_d = 0.5;
    for (const Desk& d : scene.desks) {
      const double dist = geometry::point_polygon_distance(d.corners(), centre);
      if (dist <= best_d) {
        best_d = dist;
        best = d.id;
        if (dist == 0.0) break;
      }
    }
    return best;
  };

  std::optional<DialogueState> dialogue;
  double dialogue_total_s = 0.0;
  double interaction_total_s = 0.0;
  int interactions = 0;
  double approach_started_s = -1.0;  // the robot's current approach to the person, if any
  double person_s = 0.0, robot_s = 0.0;
  double next_coverage_s = 0.0;
  Eigen::Vector2d last_robot = robot->pose().position();
  Eigen::Vector2d last_person = person.pose().position();

  const auto end_dialogue = [&](double t) {
    DialogueState d = *dialogue;
    dialogue.reset();
    robot->set_talking(false);
    person.set_talking(false);
    robot->dialogue_ended(t);
    person.dialogue_ended(t);
    const double talk = d.end_s - d.start_s;
    dialogue_total_s += talk;
    interaction_total_s += talk + d.approach_s;
    ++interactions;
    if (d.robot_asks) {
      robot->hear(d.robot_question, d.answer, t);
    } else {
      person.hear(d.person_question, d.reply, t);
    }
    log.add(r3(t), "world", "dialogue-end",
            json{{"asked_by", d.robot_asks ? "robot" : "person"},
                 {"talk_s", r3(talk)},
                 {"approach_s", r3(d.approach_s)}}
                .dump());
  };

  const auto start_robot_question = [&](double t, const RobotQuestion& q, double approach_s) {
    DialogueState d;
    d.robot_asks = true;
    d.start_s = t;
    d.approach_s = approach_s;
    d.robot_question = q;
    d.answer = person.answer(q, robot->pose().position(), t);
    const double mean = options.condition == Condition::kBidirectional
                            ? options.dialogue.robot_asks_bidirectional_mean_s
                            : options.dialogue.robot_asks_mean_s;
    d.end_s = t + draw_talk_s(dialogue_rng, mean, options.dialogue);
    ++m.questions_robot_to_human;
    json j;
    j["question"] = question_json(q.question);
    j["about_from_s"] = r3(q.about_from_s);
    j["about_to_s"] = r3(q.about_to_s);
    j["answer"] = answer_json(d.answer);
    j["talk_s"] = r3(d.end_s - d.start_s);
    log.add(r3(t), "world", "robot-asks", j.dump());
    dialogue = d;
    robot->set_talking(true);
    person.set_talking(true);
  };

  const auto start_person_question = [&](double t, const reasoning::PersonQuestion& q) {
    DialogueState d;
    d.robot_asks = false;
    d.start_s = t;
    d.person_question = q;
    d.reply = robot->answer(q, person.pose().position(), t);
    const double mean = options.condition == Condition::kBidirectional
                            ? options.dialogue.person_asks_bidirectional_mean_s
                            : options.dialogue.person_asks_mean_s;
    d.end_s = t + draw_talk_s(dialogue_rng, mean, options.dialogue);
    ++m.questions_human_to_robot;
    json j;
    j["question"] = person_question_text(q);
    if (const auto* h = std::get_if<reasoning::HaveYouSearchedThere>(&q)) {
      j["pointing_yaw_rad"] = r3(h->pointing_yaw_rad);
    }
    j["answer"] = reasoning::to_string(d.reply.answer.kind);
    json pts = json::array();
    for (const Eigen::Vector2d& p : d.reply.indicated_points_m)
      pts.push_back({r3(p.x()), r3(p.y())});
    j["indicated_points"] = pts;
    j["talk_s"] = r3(d.end_s - d.start_s);
    log.add(r3(t), "world", "person-asks", j.dump());
    dialogue = d;
    robot->set_talking(true);
    person.set_talking(true);
  };

  const long max_steps = static_cast<long>(std::ceil(options.time_cap_s / dt));
  double t = 0.0;
  long step = 0;
  for (; step <= max_steps; ++step) {
    t = static_cast<double>(step) * dt;
    if (progress && step % 50 == 0) progress(t, options.time_cap_s);

    // Coverage sample and trajectory row (state at the start of the step).
    if (t + 1e-9 >= next_coverage_s) {
      m.coverage_over_time.emplace_back(
          r3(t), std::round(map_coverage(floor, robot->occupancy()) * 1e4) / 1e4);
      next_coverage_s += options.coverage_sample_s;
    }
    result.trajectory.push_back({t, robot->pose(), robot->pan_rad(), robot->tilt_rad(),
                                 person.pose(), robot->activity(), person.activity()});
    if (found_count == result.targets.size() && !result.targets.empty()) break;
    if (step == max_steps) break;

    if (dialogue && t + 1e-9 >= dialogue->end_s) {
      const bool robot_asked = dialogue->robot_asks;
      end_dialogue(t);
      // thesis 5.4: in the bidirectional condition the person often asks back right away.
      if (robot_asked && person_may_ask(options.condition)) {
        RobotAppearance app{robot->pose(), std::nullopt, false};
        if (const auto q = person.want_to_ask(t, app, true)) start_person_question(t, *q);
      }
    }

    // Person.
    RobotAppearance appearance;
    appearance.pose = robot->pose();
    appearance.looking_at_desk =
        desk_in_view(scene, robot->pose(), robot->pan_rad(), robot->tilt_rad(), head, 3.5);
    appearance.talking = dialogue.has_value();
    auto t0 = Clock::now();
    const PersonStepResult ps = person.step(t, dt, appearance);
    person_s += seconds_since(t0);
    for (const int desk : ps.searched_desks) record_search(t, Searcher::kPerson, desk);
    for (const std::size_t i : ps.found_targets) record_find(t, Searcher::kPerson, i);

    // Oracle: the person's truth for free.
    if (options.condition == Condition::kOracle) {
      OracleFeed feed;
      feed.person_m = person.pose().position();
      for (const int id : person.searched_desks()) {
        if (const Desk* d = scene.find_desk(id)) feed.searched_desk_outlines.push_back(outline(*d));
      }
      if (const auto next = person.next_desk()) {
        if (const Desk* d = scene.find_desk(*next)) feed.next_desk_outline = outline(*d);
      }
      robot->oracle(feed, t);
    }

    // Robot.
    sensors.place_person(person.pose().position());
    t0 = Clock::now();
    const RobotStepResult rs = robot->step(t, dt, sensors);
    robot_s += seconds_since(t0);
    if (rs.decision_wall_ms) result.timing.decision_wall_ms.push_back(*rs.decision_wall_ms);
    for (const RobotSearchedDesk& sd : rs.searched_desks) {
      if (const auto id = true_desk_of(sd.centre_m)) {
        record_search(t, Searcher::kRobot, *id, sd.target_desk_id == sd.robot_desk_id);
      } else {
        log.add(r3(t), "world", "robot-searched-no-desk",
                json{{"robot_desk", sd.robot_desk_id},
                     {"centre", {r3(sd.centre_m.x()), r3(sd.centre_m.y())}}}
                    .dump());
      }
    }
    for (const Eigen::Vector3d& p : rs.target_detections) {
      std::optional<std::size_t> match;
      double best = options.target_match_m;
      for (std::size_t i = 0; i < result.targets.size(); ++i) {
        const double d = (result.targets[i].center - p).norm();
        if (d <= best) best = d, match = i;
      }
      if (match && !found[*match]) {
        record_find(t, Searcher::kRobot, *match);
      } else if (!match) {
        log.add(r3(t), "world", "false-target",
                json{{"x", r3(p.x())}, {"y", r3(p.y())}, {"z", r3(p.z())}}.dump());
      }
    }

    // Dialogue starts.
    const std::string activity = robot->activity();
    if (activity.find("approach") != std::string::npos) {
      if (approach_started_s < 0.0) approach_started_s = t;
    } else if (!dialogue) {
      approach_started_s = -1.0;
    }
    if (!dialogue && robot_may_ask(options.condition)) {
      if (const auto q = robot->want_to_ask(t)) {
        start_robot_question(t, *q, approach_started_s >= 0.0 ? t - approach_started_s : 0.0);
        approach_started_s = -1.0;
      }
    }
    if (!dialogue && person_may_ask(options.condition)) {
      RobotAppearance app = appearance;
      app.pose = robot->pose();
      const bool in_range = (robot->pose().position() - person.pose().position()).norm() <=
                            options.person.attention_range_m;
      if (in_range) {
        if (const auto q = person.want_to_ask(t, app, false)) start_person_question(t, *q);
      }
    }

    // Distances as the world sees the agents move.
    const Eigen::Vector2d rp = robot->pose().position(), pp = person.pose().position();
    m.robot_distance_m += (rp - last_robot).norm();
    m.human_distance_m += (pp - last_person).norm();
    last_robot = rp;
    last_person = pp;
  }
  if (dialogue) end_dialogue(t);

  m.time_s = r3(t);
  m.completed = !result.targets.empty() && found_count == result.targets.size();
  m.robot_distance_m = r3(m.robot_distance_m);
  m.human_distance_m = r3(m.human_distance_m);
  m.total_distance_m = r3(m.robot_distance_m + m.human_distance_m);
  m.dialogue_time_s = r3(dialogue_total_s);
  m.interaction_time_mean_s = interactions > 0 ? r3(interaction_total_s / interactions) : 0.0;
  m.decisions = static_cast<int>(robot->counters().decisions);
  log.add(r3(t), "world", "run-end",
          json{{"completed", m.completed},
               {"time_s", m.time_s},
               {"duplicate_searches", m.duplicate_searches}}
              .dump());

  RunTiming& timing = result.timing;
  timing.wall_s = seconds_since(wall0);
  timing.real_time_factor = timing.wall_s > 0.0 ? t / timing.wall_s : 0.0;
  const RobotTiming& rt = robot->timing();
  const double robot_own_s = robot_s - sensors.render_s() - sensors.laser_s();
  const double robot_staged_s =
      rt.laser_s + rt.mapping_s + rt.perception_s + rt.reasoning_s + rt.navigation_s;
  timing.stage_s = {{"render", sensors.render_s()},
                    {"laser_raycast", sensors.laser_s()},
                    {"person", person_s},
                    {"robot_laser", rt.laser_s},
                    {"robot_mapping", rt.mapping_s},
                    {"robot_perception", rt.perception_s},
                    {"robot_reasoning", rt.reasoning_s},
                    {"robot_navigation", rt.navigation_s},
                    {"robot_other", std::max(0.0, robot_own_s - robot_staged_s)},
                    {"world", std::max(0.0, timing.wall_s - person_s - robot_s)}};
  if (robot_out) *robot_out = std::move(robot);
  return result;
}

std::vector<std::string> scalar_metric_names() {
  return {"time_s",
          "completed",
          "targets",
          "targets_found_robot",
          "targets_found_person",
          "desk_searches_robot",
          "desk_searches_person",
          "duplicate_searches",
          "duplicate_searches_robot",
          "duplicate_searches_person",
          "desk_searches_robot_chosen",
          "duplicate_searches_robot_chosen",
          "robot_distance_m",
          "human_distance_m",
          "total_distance_m",
          "questions_robot_to_human",
          "questions_human_to_robot",
          "dialogue_time_s",
          "interaction_time_mean_s",
          "decisions"};
}

double metric_value(const RunMetrics& m, const std::string& name) {
  if (name == "time_s") return m.time_s;
  if (name == "completed") return m.completed ? 1.0 : 0.0;
  if (name == "targets") return m.targets;
  if (name == "targets_found_robot") return m.targets_found_robot;
  if (name == "targets_found_person") return m.targets_found_person;
  if (name == "desk_searches_robot") return m.desk_searches_robot;
  if (name == "desk_searches_person") return m.desk_searches_person;
  if (name == "duplicate_searches") return m.duplicate_searches;
  if (name == "duplicate_searches_robot") return m.duplicate_searches_robot;
  if (name == "duplicate_searches_person") return m.duplicate_searches_person;
  if (name == "desk_searches_robot_chosen") return m.desk_searches_robot_chosen;
  if (name == "duplicate_searches_robot_chosen") return m.duplicate_searches_robot_chosen;
  if (name == "robot_distance_m") return m.robot_distance_m;
  if (name == "human_distance_m") return m.human_distance_m;
  if (name == "total_distance_m") return m.total_distance_m;
  if (name == "questions_robot_to_human") return m.questions_robot_to_human;
  if (name == "questions_human_to_robot") return m.questions_human_to_robot;
  if (name == "dialogue_time_s") return m.dialogue_time_s;
  if (name == "interaction_time_mean_s") return m.interaction_time_mean_s;
  if (name == "decisions") return m.decisions;
  throw std::out_of_range("no scalar metric named '" + name + "'");
}

std::string metrics_to_json(const RunMetrics& m) {
  json j;
  j["scene"] = m.scene;
  j["condition"] = to_string(m.condition);
  j["seed"] = m.seed;
  for (const std::string& name : scalar_metric_names()) {
    if (name == "completed") {
      j[name] = m.completed;
    } else {
      const double v = metric_value(m, name);
      const auto ends_with = [&](const char* suffix) {
        const std::string sfx(suffix);
        return name.size() >= sfx.size() &&
               name.compare(name.size() - sfx.size(), sfx.size(), sfx) == 0;
      };
      if (!ends_with("_s") && !ends_with("_m")) {  // counts
        j[name] = static_cast<long long>(v);
      } else {
        j[name] = v;
      }
    }
  }
  json cov = json::array();
  for (const auto& [t, f] : m.coverage_over_time) cov.push_back({t, f});
  j["coverage_over_time"] = cov;
  return j.dump(2) + "\n";
}

}  // namespace coseek::sim
