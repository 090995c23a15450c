# thesis_office: the default scene of `coseek run` and `coseek experiment`, calibrated so that
# its `none` condition matches the thesis's magnitudes (Table 5.1: 156.33 s, 126.33 m, 2.95
# duplicate searches with three apples). Written by scripts/thesis_office.py; the procedure and
# every variant tried are in docs/thesis_office.md.
#
# 4 rooms of 6 m x 12 m north of a 2 m corridor;
# each room has a door from the corridor, 3 back-to-back desk pairs and (with screens) a 1.6 m
# screen between neighbouring blocks. Robot and person start at the corridor's east end.
name: thesis_office
description: "Office floor, 24 m x 14 m: 4 rooms off a corridor, 24 desks, screens between desk blocks"

defaults:
  desk: {size: [1.2, 0.7], top_height: 0.72, top_thickness: 0.03, leg_width: 0.05}
  wall: {thickness: 0.15, height: 2.6}

walls:
  - {from: [0, 0], to: [24, 0]}
  - {from: [24, 0], to: [24, 14]}
  - {from: [24, 14], to: [0, 14]}
  - {from: [0, 14], to: [0, 0]}
  - {from: [0, 2], to: [2.4, 2]}
  - {from: [3.6, 2], to: [8.4, 2]}
  - {from: [9.6, 2], to: [14.4, 2]}
  - {from: [15.6, 2], to: [20.4, 2]}
  - {from: [21.6, 2], to: [24, 2]}
  - {from: [6, 2], to: [6, 14]}
  - {from: [12, 2], to: [12, 14]}
  - {from: [18, 2], to: [18, 14]}

desks:
  - {id: 1, center: [3, 4.82]}
  - {id: 2, center: [3, 5.72]}
  - {id: 3, center: [3, 7.75]}
  - {id: 4, center: [3, 8.65]}
  - {id: 5, center: [3, 10.68]}
  - {id: 6, center: [3, 11.58]}
  - {id: 7, center: [9, 4.82]}
  - {id: 8, center: [9, 5.72]}
  - {id: 9, center: [9, 7.75]}
  - {id: 10, center: [9, 8.65]}
  - {id: 11, center: [9, 10.68]}
  - {id: 12, center: [9, 11.58]}
  - {id: 13, center: [15, 4.82]}
  - {id: 14, center: [15, 5.72]}
  - {id: 15, center: [15, 7.75]}
  - {id: 16, center: [15, 8.65]}
  - {id: 17, center: [15, 10.68]}
  - {id: 18, center: [15, 11.58]}
  - {id: 19, center: [21, 4.82]}
  - {id: 20, center: [21, 5.72]}
  - {id: 21, center: [21, 7.75]}
  - {id: 22, center: [21, 8.65]}
  - {id: 23, center: [21, 10.68]}
  - {id: 24, center: [21, 11.58]}

boxes:
  - {name: screen_1, kind: partition, center: [2.6, 6.73], size: [3.6, 0.06, 1.6]}
  - {name: screen_2, kind: partition, center: [2.6, 9.67], size: [3.6, 0.06, 1.6]}
  - {name: shelf_3, kind: shelf, center: [1.4, 13.68], size: [1.8, 0.4, 1.8]}
  - {name: screen_4, kind: partition, center: [8.6, 6.73], size: [3.6, 0.06, 1.6]}
  - {name: screen_5, kind: partition, center: [8.6, 9.67], size: [3.6, 0.06, 1.6]}
  - {name: shelf_6, kind: shelf, center: [7.4, 13.68], size: [1.8, 0.4, 1.8]}
  - {name: screen_7, kind: partition, center: [14.6, 6.73], size: [3.6, 0.06, 1.6]}
  - {name: screen_8, kind: partition, center: [14.6, 9.67], size: [3.6, 0.06, 1.6]}
  - {name: shelf_9, kind: shelf, center: [13.4, 13.68], size: [1.8, 0.4, 1.8]}
  - {name: screen_10, kind: partition, center: [20.6, 6.73], size: [3.6, 0.06, 1.6]}
  - {name: screen_11, kind: partition, center: [20.6, 9.67], size: [3.6, 0.06, 1.6]}
  - {name: shelf_12, kind: shelf, center: [19.4, 13.68], size: [1.8, 0.4, 1.8]}

chairs:
  - {center: [3, 4.32], yaw_deg: 90}
  - {center: [3, 7.25], yaw_deg: 90}
  - {center: [3, 10.18], yaw_deg: 90}
  - {center: [9, 4.32], yaw_deg: 90}
  - {center: [9, 7.25], yaw_deg: 90}
  - {center: [9, 10.18], yaw_deg: 90}
  - {center: [15, 4.32], yaw_deg: 90}
  - {center: [15, 7.25], yaw_deg: 90}
  - {center: [15, 10.18], yaw_deg: 90}
  - {center: [21, 4.32], yaw_deg: 90}
  - {center: [21, 7.25], yaw_deg: 90}
  - {center: [21, 10.18], yaw_deg: 90}

targets: {count: 3, radius: 0.04}

robot_start: {x: 22.4, y: 1, yaw_deg: 180}
person_start: {x: 23.2, y: 1, yaw_deg: 180}
