# Frontier Exploration on the office scene (thesis 3.4): only the part east of the partition is
# known (x >= 6.6 m); west of it is unknown space. The known desks (11-15) are all covered, by
# the person (11-14) or the robot (15), so the robot goes to the frontier of least travel time.
# The partition (x = 6.6, y 1.2..4.2) splits the boundary into two frontiers: a short one south
# of it and a long one north of it.
map:
  scene: office
  known: [{min: [6.6, 0.0], max: [14.0, 10.0]}]
desks:
  - {id: 11, searched: true}
  - {id: 12, searched: true}
  - {id: 13, searched: true}
  - {id: 14, searched: true}
observations:
  - {position: [10.5, 4.6], time_s: 0.0}
robot:
  position: [12.8, 0.9]
  searched_desks:
    - {id: 15}
# The person asks where the robot will search: it points at its planned viewpoint.
person_question: {ask: where-will-you-search}
