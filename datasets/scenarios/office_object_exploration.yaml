# Object Exploration on the office scene (thesis 3.4): the person searched the four desks behind
# the partition (11-14), the robot has seen the meeting table (15). Desks 1-10 still have surface
# neither agent covered, so the robot plans a viewpoint on one of them: candidates every 0.5 m
# around each desk, head yaw in 60 degree steps, gain = unseen desk cells in the camera frustum
# times exp(-0.1 x travel time). The map is the scene's true occupancy at the laser height.
map: {scene: office}
estimation: {desk_search_time_s: 5.0}
desks:
  - {id: 11, searched: true}
  - {id: 12, searched: true}
  - {id: 13, searched: true}
  - {id: 14, searched: true}
observations:
  - {position: [11.9, 0.9], time_s: 0.0}
  - {position: [8.8, 3.6], time_s: 9.0}
robot:
  position: [12.8, 0.9]      # the scene's robot start
  searched_desks:
    - {id: 15}               # outline from the map
