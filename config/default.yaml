# coseek defaults a user may tune (`coseek run --config FILE`, `--set section.key=value`). Every
# component takes an options struct whose in-class defaults are the values below; units are in the
# names. Each value says where it comes from: the thesis (section), the issue, or a measured reason.
# Every value is checked when it is read (a number out of its range is refused naming the key, exit
# 2); the valid ranges are listed in docs/experiments_cli.md.

# ---- run: the search run (sim/search_run.hpp) ----
run:
  dt_s: 0.1            # fixed step = the laser period (10 Hz, issue F)
  time_cap_s: 900.0    # issue F: a run not finished by then is reported as not completed
  target_match_m: 0.3  # a robot detection this near an apple finds it
  coverage_sample_s: 5.0

# ---- dialogue: talk durations (sim/search_run.hpp, DialogueTimingOptions) ----
# Talk times are log-normal; the means are set so that talk plus the simulated approach averages the
# thesis's interaction times (5.4): 9.21 s robot-to-person and 13.3 s person-to-robot in the one-way
# conditions, 15.9 s and 11.9 s per dialogue in the bidirectional one (docs/experiments.md).
dialogue:
  # Set from a 21-trial office experiment with the first guesses (7.0, 11.0, 12.0, 10.0 s), whose
  # measured approach + talk means were 8.2, 10.8 and 11.1 s: each raised by its shortfall.
  robot_asks_mean_s: 8.0                 # 9.21 s minus the robot's typical approach (about 1 s)
  # Person-to-robot: 13.3 s including the robot's approach after the call (thesis 4.2). The
  # thesis's typical approach is 13.3 s minus 11.9 s = 1.4 s: its person-to-robot dialogues in the
  # bidirectional condition (11.9 s) mostly followed the robot's own question, the robot already
  # there, and one-way participants called when they met the robot on their way (5.4).
  person_asks_mean_s: 11.9               # 13.3 s minus the typical approach (1.4 s)
  robot_asks_bidirectional_mean_s: 18.0  # bidirectional mean 17.8 s (15.9 s robot-to-person,
  person_asks_bidirectional_mean_s: 16.0 # 11.9 s person-to-robot, 23.7 s when both ask)
  sigma_log: 0.35                        # spread; the thesis reports means only
  minimum_s: 2.0                         # one question and one answer take at least this

# ---- person: the simulated person (sim/person.hpp) ----
person:
  # The model and every rule: docs/person_model.md.
  speed_mps: 1.0                # issue F: about 1.0 m/s, a calm indoor walking pace
  fov_deg: 110.0                # issue F: ~110 degree field of view
  view_range_m: 10.0            # issue F: up to ~10 m (the office is 14 m x 10 m)
  eye_height_m: 1.6             # a standing adult; sight is checked in the plane
  occluder_min_height_m: 1.2    # walls, boxes this tall hide what is behind them; desks do not
  body_radius_m: 0.25           # about half a person's shoulder width: clearance from obstacles
  search_distance_m: 1.0        # issue F: steps within ~1 m of the desk top's edge to search it
  search_time_s: 4.0            # issue F: "looking for a few seconds"
  other_choice_probability: 0.1 # issue F: a small seeded chance of not taking the nearest desk
  pointing_noise_deg: 8.0       # issue F: ~8 degree sigma of pointing answers
  answer_error_rate: 0.05       # issue F: a small error rate (a flipped yes/no, a wrong desk)
  # The robot this near a desk's edge, looking at it, in view: "it searched that desk" (the
  # robot's viewpoints lie 0.8-1.5 m from a desk's edge, sim/tour.hpp).
  saw_robot_at_desk_m: 1.5
  # issue F asks for a cooldown: a few questions per run (thesis 5.4); counted from the end of the
  # last dialogue either way (while talking the person neither searches nor walks)
  ask_cooldown_s: 30.0
  ask_back_probability: 0.5     # thesis 5.4: people often asked back after answering the robot
  attention_range_m: 7.6        # thesis 4.2: the outer bound of public distance
  sight_rate_hz: 4.0            # sight refreshed every 0.25 m of walking
  nav_resolution_m: 0.1         # walking raster: 1 m aisles stay 5 cells wide, solves stay cheap
  sight_resolution_m: 0.1       # occluder and seen-space raster: walls are 0.1-0.15 m thick
  # "Did you search here?": Yes when a desk searched in the asked interval is centred within this
  # of the pointed point (about one desk pitch), or the point lies in the hull of those desks.
  did_you_search_radius_m: 1.5
  # A point the robot indicates (a viewpoint, a desk centre) stands for the nearest desk whose
  # edge is within this: a viewpoint lies up to 1.5 m from its desk.
  indicated_desk_radius_m: 1.5
  # After a minute without seeing the robot, ask "Where have you searched?" (thesis 5.4: asking
  # helped most when the robot had been out of sight).
  long_unseen_s: 60.0
  explore_replan_s: 2.0         # least time between two exploration goals
  # What it knows of the room (docs/person_model.md, "Walking"): it plans on the walls and
  # furniture it has seen, the rest taken as open floor (the thesis's participants entered the VR
  # office for the first time); true = plans on the true floor plan
  knows_floor_plan: false
  # Attention and memory (assumptions, docs/person_model.md): a person busy searching notices 4 in
  # 5 of the robot searches it has in view (one draw per visit), and keeps what it believes about
  # the robot for 3 minutes on average (exponential; a search task lasts about 2.5 min)
  notice_probability: 0.8
  memory_mean_s: 180.0
  # thesis 5.4 hypothesis, off: allowed to ask, people watch the robot more
  asking_raises_attention: false
  raised_notice_probability: 1.0
  # Traits per trial (own seeded stream): 1 in 5 never asks of its own accord (thesis 5.4: "some
  # participants refrained from asking questions"; assumed share), the ask-back probability
  # varies by +-0.25 between people (assumed), and a person walks up to 0-5 m out of its way to
  # ask (uniform; thesis 5.4: some did not ask "due to the robot's distance"; assumed bound)
  never_ask_probability: 0.2
  ask_back_spread: 0.25
  detour_max_m: 5.0
  rechoose_after_dialogue: true  # thesis 5.4: picks a target closer to where it stands after asking

# ---- robot: the robot agent (sim/robot_agent.hpp) ----
robot:
  # Calibrated on thesis_office's none condition within HSR's range (0.2 m/s, the lab's viewpoint
  # planner, to 0.83 m/s, its top speed): 0.2 gave too few duplicates, 0.4 and more too many
  # (docs/thesis_office.md)
  speed_mps: 0.3
  turn_rate_rad_s: 0.8          # HSR-like yaw rate (sim::MotionOptions)
  head_rate_rad_s: 1.5          # pan/tilt speed limit (sim::MotionOptions)
  radius_m: 0.25                # issue F: 0.25 m footprint; the planning grid is inflated by it
  laser_rate_hz: 10.0           # issue F: laser ~10 Hz
  camera_rate_hz: 2.0           # issue F: RGB-D ~2 Hz
  decision_rate_hz: 1.0         # issue F: decisions about 1 Hz and on events
  grid_resolution_m: 0.05       # the mapping pipeline's default (docs/map_command.md)
  voxel_resolution_m: 0.05      # the mapping pipeline's default
  camera_max_range_m: 3.5       # Xtion depth range (thesis 5.1)
  depth_stride: 2               # every 2nd depth pixel into the voxel map: the robot's time budget
  searched_fraction: 0.9        # issue F: a desk is searched once 90 % of its top was seen
  ask_distance_m: 2.0           # walks this near the person (in view) to ask
  # issue F: cooldown between questions; 20 s lets the person search a desk and walk on. Counted
  # from the end of the last dialogue either way: while talking the person does nothing new.
  ask_cooldown_s: 20.0
  # The desk the person said it searches next (pointing answer, or its own "Have you searched
  # there?" answered No) holds as its plan for this long: at 1 m/s the person crosses the 14 m x
  # 10 m office in about 17 s and searches a desk in 4 s, so a plan not carried out in 30 s has
  # changed. While it holds the robot does not ask "Where will you search next?" again.
  told_intention_max_s: 30.0
  person_unseen_after_s: 2.0    # thesis 3.3.1: a gap this long starts a route estimation at the next sighting
  # thesis 3.3.2: while the person is unseen the prediction runs from its last sighting with the
  # elapsed time added, at most this often (in view: every 2 s, the person walks about 2 m). Each
  # unseen prediction re-marches travel times over a map that changes on every scan; every 2 s
  # cost about a quarter more CPU per run than every 6 s, for duplicates within 21 trials' noise
  # (docs/experiments.md, item 11)
  unseen_prediction_interval_s: 6.0
  observed_search_distance_m: 1.3  # a person standing this near a desk (its 1 m search distance plus
                                   # detection error) ...
  observed_search_min_s: 3.0       # ... for this long is seen searching it (person search_time_s is 4 s)
  searched_min_area_m2: 0.3     # the desk detector's smallest desk: smaller polygons are never searched
  searched_ring_fraction: 0.9   # of the 0.15 m ring around the polygon in camera view: a desk cut by the image border does not count
  viewpoint_dwell_s: 4.0        # waiting at a desk viewpoint for the top to be covered (2 Hz: 8 frames)
  desk_view_attempts: 3         # viewpoints per desk before its unseen rest is left to the person
  approach_timeout_s: 30.0      # gives up walking to the person (1 m/s against 0.3 m/s)
  obstacle_min_z_m: 0.35        # voxel band added to the laser plane (0.3 m): chair seats, desk tops
  obstacle_max_z_m: 1.5         # up to the HSR's height while driving
  # Body (docs/robot_agent.md, "Body"): HSR's published dimensions, a 430 mm base diameter and
  # 1005 mm height with the torso down (its head camera sits near the top, robot::HeadOptions).
  # The band above ends at body_height_m; the cylinder is checked with FCL against the voxel map.
  body_radius_m: 0.215          # HSR: 430 mm diameter (within the planner's 0.25 m inflation)
  body_height_m: 1.0            # HSR: 1.005 m, torso down
  # ---- reasoning ----
  question_policy: thesis       # thesis 4.1.1: ask whenever several candidates remain (or: never)

# ---- The robot's reasoning (reasoning/*.hpp; docs/reasoning.md), one section per options struct.
# The robot's speed, radius and camera range above are its planning's too (one value each).

# ---- estimation: the person's past route between two sightings (thesis 3.3.1) ----
estimation:
  desk_search_time_s: 5.0       # per desk on a route; the thesis gives no value: assumed
  desk_match_fraction: 0.2      # thesis 3.3.1: a desk-only route fits when |T - elapsed| < 20 %
  overrun_fraction: 0.2         # thesis 3.3.1: a visit order is pruned when T > 120 % of elapsed
  max_nodes: 20000              # visit orders per estimation (deterministic cut): a handful of
                                # desks rarely needs more; the library's 200000 costs CPU for nothing
  max_candidates: 10000         # a bound the thesis does not give: assumed
  direct_route_is_candidate: true  # the straight walk (no desk) is judged like any route: assumed

# ---- prediction: the person's next route (thesis 3.3.2) ----
prediction:
  horizon_s: 10.0               # thesis 3.3.2: the prediction time
  branch_window_s: 3.0          # thesis 3.3.2: a start within 3 s of the nearest one branches
  desk_search_time_s: 5.0       # thesis 3.3.2: a fixed search time at a desk, no value given: assumed
  frontier_time_s_per_m: 1.0    # thesis 3.3.2: time behind a frontier grows with its length; no
                                # value given: assumed
  max_candidates: 16            # a bound the thesis does not give: assumed

# ---- travel: the person's travel times as the robot models them (thesis 3.2, 3.3.1) ----
travel:
  walking_speed_mps: 1.0        # issue F's person walks about 1 m/s (the robot never reads the
                                # simulated person's speed_mps)
  unknown_speed_mps: 1.0        # thesis 3.3.1: the minimum stay through the unknown; no speed given:
                                # assumed the known-space one
  same_frontier_min_stay_s: 5.0 # thesis 3.3.1: leaving and re-entering at the same frontier
  fmm_order: 1                  # thesis 3.2, eq. 3.1: first-order upwind (2: second order)

# ---- questions: the robot's questions (thesis 4.1.2) ----
questions:
  deviation_gap_threshold_s: 2.0  # thesis 4.1.2 "a certain threshold", no value given: assumed
  open_question_when: difference-above  # thesis 4.1.2 as written (or difference-at-or-below)

# ---- answers: the robot's answers to the person's questions (thesis 4.2, 4.4) ----
answers:
  attention_range_m: 7.6        # thesis 4.2: the outer bound of public distance
  pointing_margin_rad: 0.3490658503988659  # thesis 4.4.1: 20 degrees either side of a viewpoint
  cluster_max_desks: 3          # thesis 4.4.2: clusters of up to 3 nearby searched desks
  cluster_max_gap_m: 1.5        # thesis 4.4.2 "nearby", no distance given: about one desk pitch

# ---- planning: the robot's next viewpoint or frontier (thesis 3.4) ----
planning:
  candidate_spacing_m: 0.5      # Miake et al. (via thesis 3.4): viewpoint lattice spacing
  min_desk_distance_m: 0.4      # viewpoints this far from the desk's edge ...
  max_desk_distance_m: 2.0      # ... up to this; the thesis gives no values: assumed
  yaw_step_rad: 1.0471975511965976  # Miake et al.: head yaw in 60 degree steps
  desk_height_m: 0.72           # the scenes' desk tops (also the robot's desk-top plane)
  travel_decay_per_s: 0.1       # Miake et al.: gain = unseen cells x exp(-0.1 x travel time)
  # thesis 3.4: a frontier is in the person's area when this fraction of its cells lies within
  # this radius of cells the person searched, walked or is predicted to; no values given: assumed
  person_area_radius_m: 0.5
  person_area_fraction: 0.5
  leave_predicted_desks: true   # thesis 4.1.1, 3.4: desks predicted for the person are left to it
