# The person points between two searched desks 1 m apart (thesis 4.4.2): no viewpoint is within
# 20 degrees, but the cluster of the two desks subtends the direction, so Yes.
walking_speed_mps: 1.0
desks:
  - {id: 11, centre: [6.5, -0.5], searched: true}
  - {id: 12, centre: [6.5, 1.5], searched: true}
observations:
  - {position: [0.0, -4.0], time_s: 0.0}
  - {position: [0.0, 0.0], time_s: 4.0}
robot:
  position: [2.0, 0.0]
  viewpoints:
    - {kind: desk, id: 11, position: [0.0, -6.0]}
  searched_desks:
    - {id: 11, outline: [[6.0, -1.0], [7.0, -1.0], [7.0, 0.0], [6.0, 0.0]]}
    - {id: 12, outline: [[6.0, 1.0], [7.0, 1.0], [7.0, 2.0], [6.0, 2.0]]}
person_question: {ask: have-you-searched-there, pointing_deg: 4.4}
