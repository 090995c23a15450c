# One sighting, 3 s ago: the horizon grows from 10 s to 13 s. Desks 1 and 2 are 2 s and 4.5 s
# away (within 3 s of each other), so two prediction candidates start there; desk 3 (8 s) and the
# frontier (5.8 s) are beyond the window, desk 4 is already searched. With a 10 s desk search the
# first candidate goes on to the frontier next to desk 1. The robot asks "Where will you search
# next?" and the person points north, towards desk 2.
walking_speed_mps: 1.0
desks:
  - {id: 1, centre: [2.0, 0.0]}
  - {id: 2, centre: [0.0, 4.5]}
  - {id: 3, centre: [-8.0, 0.0]}
  - {id: 4, centre: [1.0, 1.0], searched: true}
frontiers:
  - {id: 1, centre: [5.0, -3.0], length_m: 3.0}
observations:
  - {position: [0.0, 0.0], time_s: 100.0}
now_s: 103.0
prediction: {desk_search_time_s: 10.0, frontier_time_s_per_m: 1.0}
policy: thesis
answer: {pointed_deg: 95}
