# office: the default scene. One open office room of 14 m x 10 m, modelled on the desk-search
# room of the collaborative search experiments (thesis chapter 5): rows of desks, shelves along
# the walls, a low partition, a meeting table, three apples hidden on random desks per trial.
#
# Units: metres, z up, yaw in degrees counter-clockwise from +x. The room spans x 0..14, y 0..10;
# the entrance corner (where robot and person start) is the south-east one.
name: office
description: "Open-plan office, 14 m x 10 m: 15 desks in back-to-back rows, shelves, a partition"

defaults:
  desk: {size: [1.2, 0.7], top_height: 0.72, top_thickness: 0.03, leg_width: 0.05}
  wall: {thickness: 0.15, height: 2.6}

# Outer walls: a closed rectangle (wall ends overlap by half the thickness, so corners close).
walls:
  - {from: [0, 0], to: [14, 0]}
  - {from: [14, 0], to: [14, 10]}
  - {from: [14, 10], to: [0, 10]}
  - {from: [0, 10], to: [0, 0]}

# Desks: width along the desk's x (1.2 m), depth along its y (0.7 m). Neighbouring desks of a
# block stand 0.2 m apart; every desk front faces an aisle of at least 1 m.
desks:
  # West block A: 2 rows x 3 desks, south row faces south, north row faces north.
  - {id: 1, center: [1.8, 1.9]}
  - {id: 2, center: [3.2, 1.9]}
  - {id: 3, center: [4.6, 1.9]}
  - {id: 4, center: [1.8, 2.8]}
  - {id: 5, center: [3.2, 2.8]}
  - {id: 6, center: [4.6, 2.8]}
  # West block B: 2 rows x 2 desks, 1.7 m north of block A.
  - {id: 7, center: [2.6, 5.2]}
  - {id: 8, center: [4.0, 5.2]}
  - {id: 9, center: [2.6, 6.1]}
  - {id: 10, center: [4.0, 6.1]}
  # East block behind the partition: 2 rows x 2 desks.
  - {id: 11, center: [8.1, 1.9]}
  - {id: 12, center: [9.5, 1.9]}
  - {id: 13, center: [8.1, 2.8]}
  - {id: 14, center: [9.5, 2.8]}
  # Meeting table in the north-east.
  - {id: 15, center: [10.0, 7.0], size: [2.0, 1.0], color: [175, 140, 95]}

# Static furniture. size is [x, y, height] before yaw; base_z lifts a box off the floor.
boxes:
  - {name: shelf_north_1, kind: shelf, center: [2.0, 9.725], size: [2.0, 0.4, 1.8]}
  - {name: shelf_north_2, kind: shelf, center: [4.2, 9.725], size: [2.0, 0.4, 1.8]}
  - {name: shelf_north_3, kind: shelf, center: [6.4, 9.725], size: [2.0, 0.4, 1.8]}
  - {name: shelf_east, kind: shelf, center: [13.725, 5.0], size: [2.0, 0.4, 1.8], yaw_deg: 90}
  - {name: cabinet_west, kind: cabinet, center: [0.325, 4.0], size: [0.5, 0.9, 1.1]}
  - {name: cabinet_south, kind: cabinet, center: [6.0, 0.325], size: [0.9, 0.5, 1.1]}
  # A low partition screening the east desks from the west ones (x = 6.6, y 1.2..4.2).
  - {name: partition, kind: partition, center: [6.6, 2.7], size: [0.06, 3.0, 1.5]}
  - {name: plant, kind: plant, center: [12.9, 9.4], size: [0.5, 0.5, 1.2], color: [60, 130, 60]}

# Office chairs (seat 0.45 m square); yaw is the direction the sitter faces.
chairs:
  - {center: [1.8, 1.4], yaw_deg: 90}
  - {center: [3.2, 1.4], yaw_deg: 90}
  - {center: [4.6, 1.4], yaw_deg: 90}
  - {center: [1.8, 3.3], yaw_deg: -90}
  - {center: [4.6, 3.3], yaw_deg: -90}
  - {center: [2.6, 6.6], yaw_deg: -90}
  - {center: [8.1, 1.4], yaw_deg: 90}
  - {center: [9.5, 3.3], yaw_deg: -90}
  - {center: [9.4, 6.25], yaw_deg: 90}
  - {center: [10.6, 6.25], yaw_deg: 90}
  - {center: [9.4, 7.75], yaw_deg: -90}
  - {center: [10.6, 7.75], yaw_deg: -90}

# Three apples (radius 4 cm) on distinct random desks, drawn from the trial seed.
targets: {count: 3, radius: 0.04}

robot_start: {x: 12.8, y: 0.9, yaw_deg: 90}
person_start: {x: 11.9, y: 0.9, yaw_deg: 90}
