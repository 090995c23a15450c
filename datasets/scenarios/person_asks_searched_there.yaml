# The person asks "Have you searched there?" pointing 19 degrees left of the robot's desk
# viewpoint (thesis 4.4.1: within the 20 degree margin, so Yes). The robot stands 5 m away, inside
# the 7.6 m attention range (4.2). The frontier viewpoint at 90 degrees is not considered because
# the robot has a desk viewpoint.
walking_speed_mps: 1.0
desks:
  - {id: 1, centre: [6.0, 0.0], searched: true}
  - {id: 2, centre: [6.5, 3.0], searched: true}
observations:
  - {position: [0.0, -4.0], time_s: 0.0}
  - {position: [0.0, 0.0], time_s: 4.0}
robot:
  position: [3.0, -4.0]
  viewpoints:
    - {kind: frontier, id: 1, position: [0.0, 5.0]}
    - {kind: desk, id: 1, position: [5.0, 0.0]}
  next_viewpoint: [6.0, 4.5]
  searched_desks:
    - {id: 1, outline: [[5.5, -0.5], [6.5, -0.5], [6.5, 0.5], [5.5, 0.5]]}
    - {id: 2, outline: [[6.0, 2.5], [7.0, 2.5], [7.0, 3.5], [6.0, 3.5]]}
person_question: {ask: have-you-searched-there, pointing_deg: 19}
