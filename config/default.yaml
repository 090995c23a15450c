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
robot: {}
