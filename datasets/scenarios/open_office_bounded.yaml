# Twelve desks in an open office and two frontiers, 40 s between the sightings: many visit
# orders fit, and the enumeration stops at the node bound (max_nodes), reported as "cut".
walking_speed_mps: 1.0
desks:
  - {id: 1, centre: [2.0, 2.0]}
  - {id: 2, centre: [5.0, 2.0]}
  - {id: 3, centre: [8.0, 2.0]}
  - {id: 4, centre: [11.0, 2.0]}
  - {id: 5, centre: [2.0, 5.0]}
  - {id: 6, centre: [5.0, 5.0]}
  - {id: 7, centre: [8.0, 5.0]}
  - {id: 8, centre: [11.0, 5.0]}
  - {id: 9, centre: [2.0, 8.0]}
  - {id: 10, centre: [5.0, 8.0]}
  - {id: 11, centre: [8.0, 8.0]}
  - {id: 12, centre: [11.0, 8.0]}
frontiers:
  - {id: 1, centre: [14.0, 10.0], length_m: 2.0}
  - {id: 2, centre: [0.0, 10.0], length_m: 3.0}
observations:
  - {position: [0.0, 0.0], time_s: 0.0}
  - {position: [12.0, 0.0], time_s: 40.0}
estimation: {desk_search_time_s: 3.0, max_nodes: 2000}
prediction: {desk_search_time_s: 3.0}
policy: thesis
