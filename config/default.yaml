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
# Talk times are log-normal; the means are set so that talk plus the simulated approach averages the
# thesis's interaction times (5.4): 9.21 s robot-to-person and 13.3 s person-to-robot in the one-way
# conditions, 15.9 s and 11.9 s per dialogue in the bidirectional one (docs/experiments.md).
dialogue:
  robot_asks_mean_s: 7.0                 # 9.21 s minus the robot's typical approach
  person_asks_mean_s: 11.0               # 13.3 s minus the person's typical turn to the robot
  robot_asks_bidirectional_mean_s: 12.0  # 15.9 s minus the approach
  person_asks_bidirectional_mean_s: 10.0 # 11.9 s (asked back on the spot: little approach)
  sigma_log: 0.35                        # spread; the thesis reports means only
  minimum_s: 2.0                         # one question and one answer take at least this

# ---- person: the simulated person (sim/person.hpp) ----
person: {}

# ---- robot: the robot agent (sim/robot_agent.hpp) ----
robot:
  speed_mps: 0.3                # thesis 5.1 / issue F: HSR-like base, about 0.3 m/s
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
  ask_cooldown_s: 20.0          # issue F: cooldown between questions; 20 s lets the person search a desk and walk on
  person_unseen_after_s: 2.0    # thesis 3.3.1: a gap this long starts a route estimation at the next sighting
  searched_min_area_m2: 0.3     # the desk detector's smallest desk: smaller polygons are never searched
  searched_ring_fraction: 0.9   # of the 0.15 m ring around the polygon in camera view: a desk cut by the image border does not count
  viewpoint_dwell_s: 4.0        # waiting at a desk viewpoint for the top to be covered (2 Hz: 8 frames)
  desk_view_attempts: 3         # viewpoints per desk before its unseen rest is left to the person
  approach_timeout_s: 30.0      # gives up walking to the person (1 m/s against 0.3 m/s)
  obstacle_min_z_m: 0.35        # voxel band added to the laser plane (0.3 m): chair seats, desk tops
  obstacle_max_z_m: 1.5         # up to the HSR's height while driving
