# coseek defaults a user may tune (`coseek run --config FILE`, `--set section.key=value`). Every
# component takes an options struct whose in-class defaults are the values below; units are in the
# names. Each value says where it comes from: the thesis (section), the issue, or a measured reason.

# ---- run: the search run (sim/search_run.hpp) ----
run:
  dt_s: 0.1            # fixed step = the laser period (10 Hz, issue F)
  time_cap_s: 900.0    # issue F: a run not finished by then is reported as not completed
  target_match_m: 0.3  # a robot detection this near an apple finds it
  coverage_sample_s: 5.0

# ---- dialogue: talk durations (sim/search_run.hpp, DialogueTimingOptions) ----
dialogue: {}

# ---- person: the simulated person (sim/person.hpp) ----
person:
  speed_mps: 1.0               # issue F: about 1.0 m/s, a calm indoor walking pace
  fov_deg: 110.0               # issue F: ~110 degree field of view (binocular human view)
  view_range_m: 10.0           # issue F: up to ~10 m (the office is 14 m x 10 m)
  eye_height_m: 1.6            # standing adult; sight is checked in the plane
  occluder_min_height_m: 1.2   # walls and boxes this tall block the view of a standing person; desks do not
  body_radius_m: 0.25          # shoulder half-width: clearance kept from every obstacle
  search_distance_m: 1.0       # issue F: steps within ~1 m of the desk top's edge to search it
  search_time_s: 4.0           # issue F: "looking for a few seconds"
  other_choice_probability: 0.1  # issue F: a small seeded chance of not taking the nearest desk
  pointing_noise_deg: 8.0      # issue F: ~8 degree sigma of pointing answers
  answer_error_rate: 0.05      # issue F: a small error rate (a flipped yes/no, a wrong desk)
  saw_robot_at_desk_m: 1.5     # robot this near a desk's edge and looking at it: the robot's viewpoints lie 0.8-1.5 m off (tour)
  ask_cooldown_s: 30.0         # issue F asks for a cooldown; 30 s keeps questions to a few per run, as in thesis 5.4
  ask_back_probability: 0.5    # thesis 5.4: people "often" asked back after answering the robot
  attention_range_m: 7.6       # thesis 4.2: the outer bound of public distance
  sight_rate_hz: 4.0           # sight is refreshed 4 times a second: at 1 m/s that is every 0.25 m
  nav_resolution_m: 0.1        # walking raster: 0.1 m keeps the 1 m aisles 5 cells wide and travel-time solves cheap
  sight_resolution_m: 0.1      # occluder and seen-space raster: walls are 0.1-0.15 m thick
  did_you_search_radius_m: 1.5 # "Did you search here?": Yes when a desk searched then is centred within 1.5 m of the pointed point (about one desk pitch)
  indicated_desk_radius_m: 1.5 # a point the robot indicates (a viewpoint or a desk centre) stands for the nearest desk within 1.5 m of its edge
  long_unseen_s: 60.0          # after a minute without seeing the robot, ask "Where have you searched?" (thesis 5.4: useful when the robot was out of sight)
  explore_replan_s: 2.0        # least time between two exploration goals (a new goal once the old one is seen)

# ---- robot: the robot agent (sim/robot_agent.hpp) ----
robot: {}
