# The Figure 3.3 situation under the "never" policy: two estimation candidates stay unresolved and
# no question is asked, so the answer selects nothing.
walking_speed_mps: 1.0
desks:
  - {id: 1, centre: [2.0, 2.0]}
  - {id: 2, centre: [6.0, 2.0]}
frontiers:
  - {id: 1, centre: [3.0, 5.0], length_m: 2.0}
  - {id: 2, centre: [7.0, 5.0], length_m: 2.0}
observations:
  - {position: [0.0, 0.0], time_s: 0.0}
  - {position: [9.0, 0.0], time_s: 10.0}
travel_times:
  - {from: observation 0, to: observation 1, s: 30.0}
  - {from: observation 0, to: desk 1, s: 2.0}
  - {from: observation 0, to: desk 2, s: 3.0}
  - {from: desk 1, to: desk 2, s: 3.0}
  - {from: desk 1, to: observation 1, s: 3.0}
  - {from: desk 2, to: observation 1, s: 2.5}
  - {from: observation 0, to: frontier 1, s: 3.0}
  - {from: observation 0, to: frontier 2, s: 6.0}
  - {from: frontier 1, to: observation 1, s: 6.0}
  - {from: frontier 2, to: observation 1, s: 4.0}
min_stays:
  - {from: frontier 1, to: frontier 2, s: 3.0}
estimation: {desk_search_time_s: 2.0}
prediction: {desk_search_time_s: 2.0}
policy: never
answer: yes
