# Two desk-only routes explain the 12 s between the sightings: via desk 1 (12.5 s, deviation
# 0.5 s) and via desk 2 (10 s, deviation 2 s). The deviation gap (1.5 s) exceeds the 1 s
# threshold, so by the thesis text (4.1.2) the robot asks "Where did you search?"; the person
# points south-east, towards desk 2, which selects that route.
walking_speed_mps: 1.0
desks:
  - {id: 1, centre: [0.0, 6.0]}
  - {id: 2, centre: [8.0, -4.0]}
observations:
  - {position: [0.0, 0.0], time_s: 0.0}
  - {position: [4.0, 0.0], time_s: 12.0}
travel_times:
  - {from: observation 0, to: observation 1, s: 40.0}
  - {from: observation 0, to: desk 1, s: 6.0}
  - {from: desk 1, to: observation 1, s: 6.5}
  - {from: observation 0, to: desk 2, s: 4.0}
  - {from: desk 2, to: observation 1, s: 6.0}
  - {from: desk 1, to: desk 2, s: 30.0}
estimation: {desk_search_time_s: 0.0}
question: {deviation_gap_threshold_s: 1.0, open_question_when: difference-above}
policy: thesis
answer: {pointed_deg: -50}
