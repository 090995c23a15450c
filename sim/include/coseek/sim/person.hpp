#pragma once
// The simulated person of a search run (issue F, thesis chapter 5): walks along travel-time paths
// on the true map, sees within a field of view with line of sight, learns desks as it sees them,
// searches desks, finds apples, keeps beliefs about what the robot searched, answers the robot's
// questions and, where the condition allows, asks its own. Every parameter is in PersonOptions
// (and the `person:` section of config/default.yaml, with the reason for each default).
//
// Frames: world metres, yaw counter-clockwise from +x. Desk ids are the scene's (true) ids: the
// person is part of the world, not of the robot.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coseek/core/event_log.hpp"
#include "coseek/geometry/pose.hpp"
#include "coseek/reasoning/dialogue.hpp"
#include "coseek/reasoning/person_questions.hpp"
#include "coseek/robot/messages.hpp"
#include "coseek/sim/scene.hpp"

namespace coseek::sim {

struct PersonOptions {
  double speed_mps = 1.0;
  double fov_deg = 110.0;
  double view_range_m = 10.0;
  double eye_height_m = 1.6;
  // Walls and boxes at least this tall occlude the view; desks (and lower boxes) do not.
  double occluder_min_height_m = 1.2;
  double body_radius_m = 0.25;            // clearance kept from obstacles when walking
  double search_distance_m = 1.0;         // steps within this of the desk top's edge to search it
  double search_time_s = 4.0;             // looking at the desk
  double other_choice_probability = 0.1;  // picks another known desk than the nearest
  double pointing_noise_deg = 8.0;        // sigma of pointing answers
  double answer_error_rate = 0.05;        // a wrong yes/no or a pointing at a wrong desk
  // "I saw the robot at that desk": the robot this near its edge, looking at it, in view.
  double saw_robot_at_desk_m = 1.5;
  double ask_cooldown_s = 30.0;       // from the end of the last dialogue to the next question
  double ask_back_probability = 0.5;  // bidirectional: asks right after answering the robot
  double attention_range_m = 7.6;     // thesis 4.2: asks only within this of the robot
  double sight_rate_hz = 4.0;         // how often the person updates what it sees
  double nav_resolution_m = 0.1;      // raster the person walks on (true obstacles, inflated)
  double sight_resolution_m = 0.1;    // raster of occluders and of the space it has seen
  // "Did you search here?" is answered Yes when a desk searched in the asked interval has its
  // centre within this of the pointed point (or the point lies in the hull of those desks).
  double did_you_search_radius_m = 1.5;
  // A point the robot indicates stands for the nearest desk whose top edge is within this.
  double indicated_desk_radius_m = 1.5;
  // Not seeing the robot for this long makes the person ask "Where have you searched?".
  double long_unseen_s = 60.0;
  double explore_replan_s = 2.0;  // least time between two exploration goals

  // ---- What it knows of the room (docs/person_model.md, "Walking") ----
  // false: it plans its walks on the walls and furniture it has seen, the rest taken as open
  // floor, and meets an obstacle when it sees it (or walks into it); true: on the true floor plan.
  bool knows_floor_plan = false;
  // ---- Attention and memory ("Beliefs about the robot") ----
  // Chance that it notices a robot search it has in view (drawn once per visit of the robot to a
  // desk), and the mean time it keeps a belief about the robot (exponential; 0 = never forgets).
  double notice_probability = 0.8;
  double memory_mean_s = 180.0;
  // thesis 5.4 hypothesis, off by default: allowed to ask, it watches the robot more and notices
  // its searches with this probability instead.
  bool asking_raises_attention = false;
  double raised_notice_probability = 1.0;
  // ---- Traits drawn per trial ("Traits") ----
  // The chance that this person never asks of its own accord (thesis 5.4: some refrained), the
  // spread of its ask-back probability (uniform, ask_back_probability +- this), and the most it
  // walks out of its way toward a robot it sees beyond attention range to ask (uniform in
  // [0, this]).
  double never_ask_probability = 0.2;
  double ask_back_spread = 0.25;
  double detour_max_m = 5.0;
  // thesis 5.4: after a dialogue it chooses its next target again from where it stands.
  bool rechoose_after_dialogue = true;
};

// Every tunable field by name, for the `person:` section of the YAML config and `--set`. A field
// added to PersonOptions must be added here (and to config/default.yaml with its reason).
template <class Visitor>
void visit_options(PersonOptions& o, Visitor&& v) {
  v("speed_mps", o.speed_mps);
  v("fov_deg", o.fov_deg);
  v("view_range_m", o.view_range_m);
  v("eye_height_m", o.eye_height_m);
  v("occluder_min_height_m", o.occluder_min_height_m);
  v("body_radius_m", o.body_radius_m);
  v("search_distance_m", o.search_distance_m);
  v("search_time_s", o.search_time_s);
  v("other_choice_probability", o.other_choice_probability);
  v("pointing_noise_deg", o.pointing_noise_deg);
  v("answer_error_rate", o.answer_error_rate);
  v("saw_robot_at_desk_m", o.saw_robot_at_desk_m);
  v("ask_cooldown_s", o.ask_cooldown_s);
  v("ask_back_probability", o.ask_back_probability);
  v("attention_range_m", o.attention_range_m);
  v("sight_rate_hz", o.sight_rate_hz);
  v("nav_resolution_m", o.nav_resolution_m);
  v("sight_resolution_m", o.sight_resolution_m);
  v("did_you_search_radius_m", o.did_you_search_radius_m);
  v("indicated_desk_radius_m", o.indicated_desk_radius_m);
  v("long_unseen_s", o.long_unseen_s);
  v("explore_replan_s", o.explore_replan_s);
  v("knows_floor_plan", o.knows_floor_plan);
  v("notice_probability", o.notice_probability);
  v("memory_mean_s", o.memory_mean_s);
  v("asking_raises_attention", o.asking_raises_attention);
  v("raised_notice_probability", o.raised_notice_probability);
  v("never_ask_probability", o.never_ask_probability);
  v("ask_back_spread", o.ask_back_spread);
  v("detour_max_m", o.detour_max_m);
  v("rechoose_after_dialogue", o.rechoose_after_dialogue);
}

// The person's traits of one trial, drawn from the options' distributions (its own stream).
struct PersonTraits {
  bool asks = true;                   // asks of its own accord
  double ask_back_probability = 0.5;  // after answering the robot (bidirectional)
  double detour_m = 0.0;              // walks this far out of its way to ask the robot
};

// What the person can perceive of the robot this step (the world's truth; the person uses it only
// when the robot is in its view).
struct RobotAppearance {
  geometry::Pose2 pose;
  // The (true) desk the robot's camera is looking at now, if any.
  std::optional<int> looking_at_desk;
  bool talking = false;
};

// The robot's side of the dialogue (coseek/robot/messages.hpp).
using robot::RobotQuestion;
using robot::RobotReply;

struct PersonStepResult {
  std::vector<int> searched_desks;         // desk searches completed this step (true ids)
  std::vector<std::size_t> found_targets;  // indices into the run's targets, found this step
};

class SimulatedPerson {
 public:
  // `targets` are the trial's apples; `seed` the person's stream (derive_seed of the trial seed).
  // `log` may be null. Throws coseek::Error when the person start is not on free floor.
  SimulatedPerson(const Scene& scene, std::vector<Target> targets, const PersonOptions& options,
                  std::uint64_t seed, EventLog* log);
  ~SimulatedPerson();
  SimulatedPerson(SimulatedPerson&&) noexcept;
  SimulatedPerson& operator=(SimulatedPerson&&) noexcept;

  // One fixed step: perceive (desks, the robot), decide, walk or search. While talking the person
  // stands still (the run calls set_talking).
  PersonStepResult step(double time_s, double dt_s, const RobotAppearance& robot);
  void set_talking(bool talking);
  // Whether this condition lets the person ask (the run sets it once): it then walks toward a
  // robot it wants to ask, and with asking_raises_attention watches it more.
  void set_may_ask(bool may_ask);
  // A dialogue (either way) ended: the question cooldown counts from here.
  void dialogue_ended(double time_s);

  // ---- The robot asks (the run calls these; answers are truthful up to the seeded noise) ----
  [[nodiscard]] reasoning::Answer answer(const RobotQuestion& question,
                                         const Eigen::Vector2d& robot_m, double time_s);

  // ---- The person asks ----
  // A question the person wants to ask now, if any (only called where the condition allows;
  // `just_answered` after the person answered the robot: the ask-back of the thesis).
  [[nodiscard]] std::optional<reasoning::PersonQuestion> want_to_ask(double time_s,
                                                                     const RobotAppearance& robot,
                                                                     bool just_answered);
  // The robot's reply: updates the beliefs about what the robot searched or will search.
  void hear(const reasoning::PersonQuestion& question, const RobotReply& reply, double time_s);
  // The robot found an apple (announced): the person stops looking for that one.
  void told_target_found(std::size_t target_index, double time_s);

  // ---- State ----
  [[nodiscard]] geometry::Pose2 pose() const;
  [[nodiscard]] double distance_m() const;                       // walked so far
  [[nodiscard]] const std::vector<int>& searched_desks() const;  // in order, true ids, no repeats
  // The desk the person is heading to or searching now (true id), if any: the oracle's feed.
  [[nodiscard]] std::optional<int> next_desk() const;
  // What the person is doing: "walking-to-desk", "searching", "exploring", "approaching-robot",
  // "talking", "idle".
  [[nodiscard]] std::string activity() const;
  [[nodiscard]] const PersonOptions& options() const;
  [[nodiscard]] const PersonTraits& traits() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coseek::sim
