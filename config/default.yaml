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
person: {}

# ---- robot: the robot agent (sim/robot_agent.hpp) ----
robot: {}
