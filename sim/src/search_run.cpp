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

#include "coseek/core/random.hpp"
#include "coseek/core/stopwatch.hpp"
#include "coseek/geometry/pointing.hpp"
#include "coseek/mapping/occupancy_grid.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/sensors.hpp"
#include "coseek/sim/tour.hpp"

namespace coseek::sim {
namespace {

using Clock = std::chrono::steady_clock;
using json = nlohmann::ordered_json;

// Rounds for readable, stable logs (1 mm, 1 ms).
double r3(double v) { return std::round(v * 1000.0) / 1000.0; }

std::vector<Eigen::Vector2d> outline(const Desk& d) {
  const auto c = d.corners();
  return {c.begin(), c.end()};
}

// The robot's sensors: the renderer over the true scene, with the person placed where it stands.
class WorldSensors final : public robot::RobotSensors {
 public:
  WorldSensors(const ScenePrimitives& primitives, const HeadOptions& head, std::uint64_t seed)
      : renderer_(primitives),
        head_(head),
        laser_rng_(coseek::derive_seed(seed, "sensors-laser")),
        camera_rng_(coseek::derive_seed(seed, "sensors-camera")) {}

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
  coseek::Rng laser_rng_;
  coseek::Rng camera_rng_;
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

// The person's call for the robot's attention while the robot comes (thesis 4.2): the question
// it called to ask is asked once the robot faces it.
struct PersonCall {
  reasoning::PersonQuestion question;
  double called_s = 0.0;
};

// One search run: the world, the person, the robot and the dialogue on one fixed time step, and
// the truth-side bookkeeping of searches, finds and distances (thesis 5.3). run() is the loop;
// each step of it is one member function.
class SearchRun {
 public:
  SearchRun(const Scene& scene, const RunOptions& options, const RunProgress& progress);
  RunResult run(std::unique_ptr<robot::RobotAgent>* robot_out);

 private:
  // ---- the steps of the loop ----
  void sample(double t);  // coverage figure and trajectory row (state at the start of the step)
  [[nodiscard]] bool all_found() const;
  void end_dialogue_if_due(double t);
  RobotAppearance step_person(double t);
  void feed_oracle(double t);
  void step_robot(double t);
  void start_dialogues(double t, const RobotAppearance& appearance);
  void add_distances();
  void finish(double t, std::unique_ptr<robot::RobotAgent>* robot_out);

  // ---- the world's bookkeeping ----
  void log_start();
  // `chosen`: a robot search of the desk it chose to look at (robot::RobotSearchedDesk).
  void record_search(double t, Searcher who, int desk, bool chosen = false);
  void record_find(double t, Searcher who, std::size_t index);
  // The true desk a robot-searched desk is: the one containing its centre, else the nearest
  // within 0.5 m of its top.
  [[nodiscard]] std::optional<int> true_desk_of(const Eigen::Vector2d& centre) const;
  void record_robot_detections(double t, const robot::RobotStepResult& rs);

  // ---- dialogue ----
  void end_dialogue(double t);
  void start_robot_question(double t, const RobotQuestion& q, double approach_s);
  // `approach_s`: the robot's approach after the person's call (0: asked at once, the ask-back).
  void start_person_question(double t, const reasoning::PersonQuestion& q, double approach_s = 0.0,
                             bool robot_came = true);
  void call_robot(double t, const reasoning::PersonQuestion& q);
  void advance_call(double t);
  void begin_talk(const DialogueState& d);
  double draw_talk_s(bool robot_asks);

  const Scene& scene_;
  const RunOptions& options_;
  const RunProgress& progress_;
  const Clock::time_point wall0_;
  RunResult result_;
  RunMetrics& m_;
  EventLog& log_;
  const ScenePrimitives primitives_;
  const HeadOptions head_;
  WorldSensors sensors_;
  SimulatedPerson person_;
  std::unique_ptr<robot::RobotAgent> robot_;
  coseek::Rng dialogue_rng_;
  const FloorTruth floor_;

  std::vector<bool> found_;
  std::size_t found_count_ = 0;
  std::map<int, int> searches_of_desk_;  // true desk id -> searches so far (either agent)
  std::optional<DialogueState> dialogue_;
  std::optional<PersonCall> call_;  // the person called; the robot is coming
  double dialogue_total_s_ = 0.0;
  double interaction_total_s_ = 0.0;
  int interactions_ = 0;
  double approach_started_s_ = -1.0;  // the robot's current approach to the person, if any
  double person_s_ = 0.0, robot_s_ = 0.0;
  double next_coverage_s_ = 0.0;
  Eigen::Vector2d last_robot_;
  Eigen::Vector2d last_person_;
};

RunMetrics& start_metrics(RunResult& result, const Scene& scene, const RunOptions& options) {
  RunMetrics& m = result.metrics;
  m.scene = scene.name;
  m.condition = options.condition;
  m.seed = options.seed;
  result.targets = place_targets(scene, coseek::derive_seed(options.seed, "targets"));
  m.targets = static_cast<int>(result.targets.size());
  return m;
}

SearchRun::SearchRun(const Scene& scene, const RunOptions& options, const RunProgress& progress)
    : scene_(scene),
      options_(options),
      progress_(progress),
      wall0_(Clock::now()),
      m_(start_metrics(result_, scene, options)),
      log_(result_.events),
      primitives_(build_primitives(scene, result_.targets)),
      sensors_(primitives_, head_, options.seed),
      person_(scene, result_.targets, options.person, coseek::derive_seed(options.seed, "person"),
              &log_),
      robot_(
          std::make_unique<robot::RobotAgent>(scene.robot_start, options.condition, options.robot,
                                              coseek::derive_seed(options.seed, "robot"), &log_)),
      dialogue_rng_(coseek::derive_seed(options.seed, "dialogue")),
      floor_(floor_truth(scene, options.robot.grid_resolution_m)),
      found_(result_.targets.size(), false),
      last_robot_(robot_->pose().position()),
      last_person_(person_.pose().position()) {
  person_.set_may_ask(robot::person_may_ask(options.condition));
  log_start();
}

void SearchRun::log_start() {
  json j;
  j["scene"] = scene_.name;
  j["condition"] = to_string(options_.condition);
  j["seed"] = options_.seed;
  json targets = json::array();
  for (const Target& t : result_.targets) {
    targets.push_back({{"desk", t.desk_id}, {"x", r3(t.center.x())}, {"y", r3(t.center.y())}});
  }
  j["targets"] = targets;
  log_.add(0.0, "world", "run-start", j.dump());
}

RunResult SearchRun::run(std::unique_ptr<robot::RobotAgent>* robot_out) {
  const double dt = options_.dt_s;
  const long max_steps = static_cast<long>(std::ceil(options_.time_cap_s / dt));
  double t = 0.0;
  for (long step = 0; step <= max_steps; ++step) {
    t = static_cast<double>(step) * dt;
    if (progress_ && step % 50 == 0) progress_(t, options_.time_cap_s);
    sample(t);
    if (all_found() || step == max_steps) break;
    end_dialogue_if_due(t);
    const RobotAppearance appearance = step_person(t);
    feed_oracle(t);
    step_robot(t);
    start_dialogues(t, appearance);
    add_distances();
  }
  finish(t, robot_out);
  return std::move(result_);
}

void SearchRun::sample(double t) {
  if (t + 1e-9 >= next_coverage_s_) {
    m_.coverage_over_time.emplace_back(
        r3(t), std::round(map_coverage(floor_, robot_->occupancy()) * 1e4) / 1e4);
    next_coverage_s_ += options_.coverage_sample_s;
  }
  result_.trajectory.push_back({t, robot_->pose(), robot_->pan_rad(), robot_->tilt_rad(),
                                person_.pose(), robot_->activity(), person_.activity()});
}

bool SearchRun::all_found() const {
  return found_count_ == result_.targets.size() && !result_.targets.empty();
}

void SearchRun::end_dialogue_if_due(double t) {
  if (!dialogue_ || t + 1e-9 < dialogue_->end_s) return;
  const bool robot_asked = dialogue_->robot_asks;
  end_dialogue(t);
  // thesis 5.4: in the bidirectional condition the person often asks back right away.
  if (robot_asked && robot::person_may_ask(options_.condition)) {
    RobotAppearance app{robot_->pose(), std::nullopt, false};
    if (const auto q = person_.want_to_ask(t, app, true)) start_person_question(t, *q);
  }
}

RobotAppearance SearchRun::step_person(double t) {
  RobotAppearance appearance;
  appearance.pose = robot_->pose();
  appearance.looking_at_desk =
      desk_in_view(scene_, robot_->pose(), robot_->pan_rad(), robot_->tilt_rad(), head_, 3.5);
  appearance.talking = dialogue_.has_value();
  const auto t0 = Clock::now();
  const PersonStepResult ps = person_.step(t, options_.dt_s, appearance);
  person_s_ += seconds_since(t0);
  for (const int desk : ps.searched_desks) record_search(t, Searcher::kPerson, desk);
  for (const std::size_t i : ps.found_targets) record_find(t, Searcher::kPerson, i);
  return appearance;
}

// Oracle: the person's truth for free.
void SearchRun::feed_oracle(double t) {
  if (options_.condition != robot::Condition::kOracle) return;
  robot::OracleFeed feed;
  feed.person_m = person_.pose().position();
  for (const int id : person_.searched_desks()) {
    if (const Desk* d = scene_.find_desk(id)) feed.searched_desk_outlines.push_back(outline(*d));
  }
  if (const auto next = person_.next_desk()) {
    if (const Desk* d = scene_.find_desk(*next)) feed.next_desk_outline = outline(*d);
  }
  robot_->oracle(feed, t);
}

void SearchRun::step_robot(double t) {
  sensors_.place_person(person_.pose().position());
  const auto t0 = Clock::now();
  const robot::RobotStepResult rs = robot_->step(t, options_.dt_s, sensors_);
  robot_s_ += seconds_since(t0);
  if (rs.decision_wall_ms) result_.timing.decision_wall_ms.push_back(*rs.decision_wall_ms);
  record_robot_detections(t, rs);
}

void SearchRun::record_robot_detections(double t, const robot::RobotStepResult& rs) {
  for (const robot::RobotSearchedDesk& sd : rs.searched_desks) {
    if (const auto id = true_desk_of(sd.centre_m)) {
      record_search(t, Searcher::kRobot, *id, sd.target_desk_id == sd.robot_desk_id);
    } else {
      log_.add(r3(t), "world", "robot-searched-no-desk",
               json{{"robot_desk", sd.robot_desk_id},
                    {"centre", {r3(sd.centre_m.x()), r3(sd.centre_m.y())}}}
                   .dump());
    }
  }
  for (const Eigen::Vector3d& p : rs.target_detections) {
    std::optional<std::size_t> match;
    double best = options_.target_match_m;
    for (std::size_t i = 0; i < result_.targets.size(); ++i) {
      const double d = (result_.targets[i].center - p).norm();
      if (d <= best) best = d, match = i;
    }
    if (match && !found_[*match]) {
      record_find(t, Searcher::kRobot, *match);
    } else if (!match) {
      log_.add(r3(t), "world", "false-target",
               json{{"x", r3(p.x())}, {"y", r3(p.y())}, {"z", r3(p.z())}}.dump());
    }
  }
}

void SearchRun::start_dialogues(double t, const RobotAppearance& appearance) {
  if (call_) advance_call(t);
  if (robot_->activity() == robot::RobotActivity::kApproachingPerson && !call_) {
    if (approach_started_s_ < 0.0) approach_started_s_ = t;
  } else if (!dialogue_) {
    approach_started_s_ = -1.0;
  }
  if (!dialogue_ && !call_ && robot::robot_may_ask(options_.condition)) {
    if (const auto q = robot_->want_to_ask(t)) {
      start_robot_question(t, *q, approach_started_s_ >= 0.0 ? t - approach_started_s_ : 0.0);
      approach_started_s_ = -1.0;
    }
  }
  if (!dialogue_ && !call_ && robot::person_may_ask(options_.condition)) {
    RobotAppearance app = appearance;
    app.pose = robot_->pose();
    const bool in_range = (robot_->pose().position() - person_.pose().position()).norm() <=
                          options_.person.attention_range_m;
    if (in_range) {
      if (const auto q = person_.want_to_ask(t, app, false)) call_robot(t, *q);
    }
  }
}

// thesis 4.2, 4.3.1: within attention range the person calls the robot's attention and waits
// where it stands (as while talking); the robot answers and comes to face it.
void SearchRun::call_robot(double t, const reasoning::PersonQuestion& q) {
  const Eigen::Vector2d p = person_.pose().position();
  log_.add(r3(t), "world", "person-calls",
           json{{"question", reasoning::text_of(q)},
                {"position", {r3(p.x()), r3(p.y())}},
                {"distance_m", r3((robot_->pose().position() - p).norm())}}
               .dump());
  call_ = PersonCall{q, t};
  person_.set_talking(true);
  robot_->called(p, t);
}

// The robot faces the caller (or gave up coming): the person asks the question it called for;
// after a give-up it asks from where it stands (the dialogue as without an approach).
void SearchRun::advance_call(double t) {
  const robot::CallState state = robot_->call_state();
  if (state != robot::CallState::kFacing && state != robot::CallState::kGaveUp) return;
  const PersonCall c = *call_;
  call_.reset();
  approach_started_s_ = -1.0;
  start_person_question(t, c.question, t - c.called_s, state == robot::CallState::kFacing);
}

// Distances as the world sees the agents move.
void SearchRun::add_distances() {
  const Eigen::Vector2d rp = robot_->pose().position(), pp = person_.pose().position();
  m_.robot_distance_m += (rp - last_robot_).norm();
  m_.human_distance_m += (pp - last_person_).norm();
  last_robot_ = rp;
  last_person_ = pp;
}

void SearchRun::finish(double t, std::unique_ptr<robot::RobotAgent>* robot_out) {
  if (dialogue_) end_dialogue(t);
  m_.time_s = r3(t);
  m_.completed = all_found();
  m_.robot_distance_m = r3(m_.robot_distance_m);
  m_.human_distance_m = r3(m_.human_distance_m);
  m_.total_distance_m = r3(m_.robot_distance_m + m_.human_distance_m);
  m_.dialogue_time_s = r3(dialogue_total_s_);
  m_.interaction_time_mean_s = interactions_ > 0 ? r3(interaction_total_s_ / interactions_) : 0.0;
  m_.decisions = static_cast<int>(robot_->counters().decisions);
  log_.add(r3(t), "world", "run-end",
           json{{"completed", m_.completed},
                {"time_s", m_.time_s},
                {"duplicate_searches", m_.duplicate_searches}}
               .dump());

  RunTiming& timing = result_.timing;
  timing.wall_s = seconds_since(wall0_);
  timing.real_time_factor = timing.wall_s > 0.0 ? t / timing.wall_s : 0.0;
  const robot::RobotTiming& rt = robot_->timing();
  const double robot_own_s = robot_s_ - sensors_.render_s() - sensors_.laser_s();
  const double robot_staged_s =
      rt.laser_s + rt.mapping_s + rt.perception_s + rt.reasoning_s + rt.navigation_s;
  timing.stage_s = {{"render", sensors_.render_s()},
                    {"laser_raycast", sensors_.laser_s()},
                    {"person", person_s_},
                    {"robot_laser", rt.laser_s},
                    {"robot_mapping", rt.mapping_s},
                    {"robot_perception", rt.perception_s},
                    {"robot_reasoning", rt.reasoning_s},
                    {"robot_navigation", rt.navigation_s},
                    {"robot_other", std::max(0.0, robot_own_s - robot_staged_s)},
                    {"world", std::max(0.0, timing.wall_s - person_s_ - robot_s_)}};
  if (robot_out) *robot_out = std::move(robot_);
}

void SearchRun::record_search(double t, Searcher who, int desk, bool chosen) {
  const bool duplicate = searches_of_desk_[desk] > 0;
  ++searches_of_desk_[desk];
  const bool by_robot = who == Searcher::kRobot;
  (by_robot ? m_.desk_searches_robot : m_.desk_searches_person)++;
  if (by_robot && chosen) ++m_.desk_searches_robot_chosen;
  (by_robot ? result_.robot_searched_desks : result_.person_searched_desks).push_back(desk);
  if (duplicate) {
    ++m_.duplicate_searches;
    (by_robot ? m_.duplicate_searches_robot : m_.duplicate_searches_person)++;
    if (by_robot && chosen) ++m_.duplicate_searches_robot_chosen;
    result_.duplicate_desks.push_back(desk);
  }
  json j;
  j["by"] = by_robot ? "robot" : "person";
  j["desk"] = desk;
  j["duplicate"] = duplicate;
  if (by_robot) j["chosen"] = chosen;
  log_.add(r3(t), "world", "desk-searched", j.dump());
}

void SearchRun::record_find(double t, Searcher who, std::size_t index) {
  if (found_[index]) return;
  found_[index] = true;
  ++found_count_;
  const bool by_robot = who == Searcher::kRobot;
  (by_robot ? m_.targets_found_robot : m_.targets_found_person)++;
  const Target& target = result_.targets[index];
  json j;
  j["by"] = by_robot ? "robot" : "person";
  j["target"] = index;
  j["desk"] = target.desk_id;
  log_.add(r3(t), "world", "target-found", j.dump());
  person_.told_target_found(index, t);
  robot_->told_target_found(target.center, t);
}

std::optional<int> SearchRun::true_desk_of(const Eigen::Vector2d& centre) const {
  std::optional<int> best;
  double best_d = 0.5;
  for (const Desk& d : scene_.desks) {
    const double dist = geometry::point_polygon_distance(d.corners(), centre);
    if (dist <= best_d) {
      best_d = dist;
      best = d.id;
      if (dist == 0.0) break;
    }
  }
  return best;
}

void SearchRun::end_dialogue(double t) {
  DialogueState d = *dialogue_;
  dialogue_.reset();
  robot_->set_talking(false);
  person_.set_talking(false);
  robot_->dialogue_ended(t);
  person_.dialogue_ended(t);
  const double talk = d.end_s - d.start_s;
  dialogue_total_s_ += talk;
  interaction_total_s_ += talk + d.approach_s;
  ++interactions_;
  if (d.robot_asks) {
    robot_->hear(d.robot_question, d.answer, t);
  } else {
    person_.hear(d.person_question, d.reply, t);
  }
  log_.add(r3(t), "world", "dialogue-end",
           json{{"asked_by", d.robot_asks ? "robot" : "person"},
                {"talk_s", r3(talk)},
                {"approach_s", r3(d.approach_s)}}
               .dump());
}

void SearchRun::begin_talk(const DialogueState& d) {
  dialogue_ = d;
  robot_->set_talking(true);
  person_.set_talking(true);
}

// The talk's duration: log-normal with the mean of who asks in this condition.
double SearchRun::draw_talk_s(bool robot_asks) {
  const DialogueTimingOptions& o = options_.dialogue;
  const bool both = options_.condition == robot::Condition::kBidirectional;
  const double mean_s = robot_asks
                            ? (both ? o.robot_asks_bidirectional_mean_s : o.robot_asks_mean_s)
                            : (both ? o.person_asks_bidirectional_mean_s : o.person_asks_mean_s);
  const double mu = std::log(std::max(mean_s, 1e-3)) - 0.5 * o.sigma_log * o.sigma_log;
  return std::max(o.minimum_s, std::exp(mu + o.sigma_log * coseek::standard_normal(dialogue_rng_)));
}

void SearchRun::start_robot_question(double t, const RobotQuestion& q, double approach_s) {
  DialogueState d;
  d.robot_asks = true;
  d.start_s = t;
  d.approach_s = approach_s;
  d.robot_question = q;
  d.answer = person_.answer(q, robot_->pose().position(), t);
  d.end_s = t + draw_talk_s(true);
  ++m_.questions_robot_to_human;
  json j;
  j["question"] = question_json(q.question);
  j["about_from_s"] = r3(q.about_from_s);
  j["about_to_s"] = r3(q.about_to_s);
  j["answer"] = answer_json(d.answer);
  j["talk_s"] = r3(d.end_s - d.start_s);
  log_.add(r3(t), "world", "robot-asks", j.dump());
  begin_talk(d);
}

void SearchRun::start_person_question(double t, const reasoning::PersonQuestion& q,
                                      double approach_s, bool robot_came) {
  DialogueState d;
  d.robot_asks = false;
  d.start_s = t;
  d.approach_s = approach_s;
  d.person_question = q;
  d.reply = robot_->answer(q, person_.pose().position(), t);
  d.end_s = t + draw_talk_s(false);
  ++m_.questions_human_to_robot;
  json j;
  j["question"] = reasoning::text_of(q);
  if (const auto* h = std::get_if<reasoning::HaveYouSearchedThere>(&q)) {
    j["pointing_yaw_rad"] = r3(h->pointing_yaw_rad);
  }
  j["answer"] = reasoning::to_string(d.reply.answer.kind);
  json pts = json::array();
  for (const Eigen::Vector2d& p : d.reply.indicated_points_m) pts.push_back({r3(p.x()), r3(p.y())});
  j["indicated_points"] = pts;
  j["talk_s"] = r3(d.end_s - d.start_s);
  j["approach_s"] = r3(approach_s);
  if (!robot_came) j["robot_came"] = false;
  log_.add(r3(t), "world", "person-asks", j.dump());
  begin_talk(d);
}

}  // namespace

RunResult run_search(const Scene& scene, const RunOptions& options, const RunProgress& progress,
                     std::unique_ptr<robot::RobotAgent>* robot_out) {
  SearchRun run(scene, options, progress);
  return run.run(robot_out);
}

std::vector<std::string> scalar_metric_names() {
  std::vector<std::string> names;
  visit_scalar_metrics(RunMetrics{}, [&](const char* name, const auto&) { names.push_back(name); });
  return names;
}

double metric_value(const RunMetrics& m, const std::string& name) {
  std::optional<double> value;
  visit_scalar_metrics(m, [&](const char* n, const auto& v) {
    if (!value && name == n) value = static_cast<double>(v);
  });
  if (!value) throw std::out_of_range("no scalar metric named '" + name + "'");
  return *value;
}

std::string metrics_to_json(const RunMetrics& m) {
  json j;
  j["scene"] = m.scene;
  j["condition"] = to_string(m.condition);
  j["seed"] = m.seed;
  // Flags as booleans, counts as integers, times and distances as numbers.
  visit_scalar_metrics(m, [&](const char* name, const auto& v) { j[name] = v; });
  json cov = json::array();
  for (const auto& [t, f] : m.coverage_over_time) cov.push_back({t, f});
  j["coverage_over_time"] = cov;
  return j.dump(2) + "\n";
}

}  // namespace coseek::sim
