# open_plan: a large open-plan office floor, 25 m x 20 m, 47 desks. Seven blocks of 2 x 3 desks
# (south, middle and north bands), low partitions between the block columns, four desks turned
# 90 degrees in the north-west, a closed meeting room in the north-east (door in its west wall),
# shelves along the south wall and a kitchen counter on the north wall.
#
# Units: metres, z up, yaw in degrees counter-clockwise from +x.
name: open_plan
description: "Open-plan office floor, 25 m x 20 m: 47 desks, partitions, a meeting room"

defaults:
  desk: {size: [1.2, 0.7], top_height: 0.72, top_thickness: 0.03, leg_width: 0.05}
  wall: {thickness: 0.15, height: 2.8}

walls:
  # Outer rectangle.
  - {from: [0, 0], to: [25, 0]}
  - {from: [25, 0], to: [25, 20]}
  - {from: [25, 20], to: [0, 20]}
  - {from: [0, 20], to: [0, 0]}
  # Meeting room (x 18..25, y 13..20): south wall, and a west wall with a 1 m door at y 15..16.
  - {from: [18, 13], to: [25, 13], thickness: 0.12}
  - {from: [18, 13], to: [18, 14.94], thickness: 0.12}
  - {from: [18, 16.06], to: [18, 20], thickness: 0.12}

# Desks 1.2 m x 0.7 m, neighbours in a block 0.2 m apart; in each block the south row faces south
# and the north row faces north.
desks:
  # South band, block at x = 4.
  - {id: 1, center: [2.6, 2.9]}
  - {id: 2, center: [4, 2.9]}
  - {id: 3, center: [5.4, 2.9]}
  - {id: 4, center: [2.6, 3.8]}
  - {id: 5, center: [4, 3.8]}
  - {id: 6, center: [5.4, 3.8]}
  # South band, block at x = 10.
  - {id: 7, center: [8.6, 2.9]}
  - {id: 8, center: [10, 2.9]}
  - {id: 9, center: [11.4, 2.9]}
  - {id: 10, center: [8.6, 3.8]}
  - {id: 11, center: [10, 3.8]}
  - {id: 12, center: [11.4, 3.8]}
  # South band, block at x = 16.
  - {id: 13, center: [14.6, 2.9]}
  - {id: 14, center: [16, 2.9]}
  - {id: 15, center: [17.4, 2.9]}
  - {id: 16, center: [14.6, 3.8]}
  - {id: 17, center: [16, 3.8]}
  - {id: 18, center: [17.4, 3.8]}
  # Middle band, block at x = 4.
  - {id: 19, center: [2.6, 7.9]}
  - {id: 20, center: [4, 7.9]}
  - {id: 21, center: [5.4, 7.9]}
  - {id: 22, center: [2.6, 8.8]}
  - {id: 23, center: [4, 8.8]}
  - {id: 24, center: [5.4, 8.8]}
  # Middle band, block at x = 10.
  - {id: 25, center: [8.6, 7.9]}
  - {id: 26, center: [10, 7.9]}
  - {id: 27, center: [11.4, 7.9]}
  - {id: 28, center: [8.6, 8.8]}
  - {id: 29, center: [10, 8.8]}
  - {id: 30, center: [11.4, 8.8]}
  # Middle band, block at x = 16.
  - {id: 31, center: [14.6, 7.9]}
  - {id: 32, center: [16, 7.9]}
  - {id: 33, center: [17.4, 7.9]}
  - {id: 34, center: [14.6, 8.8]}
  - {id: 35, center: [16, 8.8]}
  - {id: 36, center: [17.4, 8.8]}
  # North band, block at x = 10.
  - {id: 37, center: [8.6, 12.9]}
  - {id: 38, center: [10, 12.9]}
  - {id: 39, center: [11.4, 12.9]}
  - {id: 40, center: [8.6, 13.8]}
  - {id: 41, center: [10, 13.8]}
  - {id: 42, center: [11.4, 13.8]}
  # North-west: two pairs of desks turned 90 degrees (their width runs along y).
  - {id: 43, center: [1.9, 13.9], yaw_deg: 90}
  - {id: 44, center: [1.9, 15.3], yaw_deg: 90}
  - {id: 45, center: [2.8, 13.9], yaw_deg: 90}
  - {id: 46, center: [2.8, 15.3], yaw_deg: 90}
  # Meeting room table.
  - {id: 47, center: [21.5, 16.5], size: [2.4, 1.2], color: [175, 140, 95]}

boxes:
  # Shelves along the south wall.
  - {name: shelf_south_1, kind: shelf, center: [3, 0.28], size: [2.0, 0.4, 1.8]}
  - {name: shelf_south_2, kind: shelf, center: [9, 0.28], size: [2.0, 0.4, 1.8]}
  - {name: shelf_south_3, kind: shelf, center: [15, 0.28], size: [2.0, 0.4, 1.8]}
  - {name: shelf_south_4, kind: shelf, center: [21, 0.28], size: [2.0, 0.4, 1.8]}
  # Low partitions between the block columns, one per band.
  - {name: partition_1, kind: partition, center: [7.0, 3.36], size: [0.06, 2.4, 1.4]}
  - {name: partition_2, kind: partition, center: [13.0, 3.36], size: [0.06, 2.4, 1.4]}
  - {name: partition_3, kind: partition, center: [7.0, 8.36], size: [0.06, 2.4, 1.4]}
  - {name: partition_4, kind: partition, center: [13.0, 8.36], size: [0.06, 2.4, 1.4]}
  # Kitchen counter and fridge on the north wall.
  - {name: kitchen_counter, kind: cabinet, center: [10.0, 19.6], size: [3.0, 0.6, 0.9], color: [190, 190, 180]}
  - {name: fridge, kind: cabinet, center: [12.0, 19.6], size: [0.7, 0.65, 1.8], color: [225, 225, 225]}
  # Cabinets on the east wall, a shelf on the west wall, a shelf in the meeting room.
  - {name: cabinet_east_1, kind: cabinet, center: [24.675, 5.0], size: [0.5, 0.9, 1.1]}
  - {name: cabinet_east_2, kind: cabinet, center: [24.675, 8.0], size: [0.5, 0.9, 1.1]}
  - {name: shelf_west, kind: shelf, center: [0.275, 10.0], size: [2.0, 0.4, 1.8], yaw_deg: 90}
  - {name: shelf_meeting, kind: shelf, center: [24.725, 16.5], size: [2.0, 0.4, 1.8], yaw_deg: 90}
  - {name: plant_1, kind: plant, center: [17.4, 12.4], size: [0.5, 0.5, 1.2], color: [60, 130, 60]}
  - {name: plant_2, kind: plant, center: [0.6, 19.4], size: [0.5, 0.5, 1.2], color: [60, 130, 60]}

# Chairs (yaw: the direction the sitter faces).
chairs:
  - {center: [4, 2.4], yaw_deg: 90}
  - {center: [4, 4.3], yaw_deg: -90}
  - {center: [8.6, 2.4], yaw_deg: 90}
  - {center: [11.4, 2.4], yaw_deg: 90}
  - {center: [8.6, 4.3], yaw_deg: -90}
  - {center: [11.4, 4.3], yaw_deg: -90}
  - {center: [16, 2.4], yaw_deg: 90}
  - {center: [16, 4.3], yaw_deg: -90}
  - {center: [4, 7.4], yaw_deg: 90}
  - {center: [4, 9.3], yaw_deg: -90}
  - {center: [8.6, 7.4], yaw_deg: 90}
  - {center: [11.4, 7.4], yaw_deg: 90}
  - {center: [8.6, 9.3], yaw_deg: -90}
  - {center: [11.4, 9.3], yaw_deg: -90}
  - {center: [16, 7.4], yaw_deg: 90}
  - {center: [16, 9.3], yaw_deg: -90}
  - {center: [10, 12.4], yaw_deg: 90}
  - {center: [10, 14.3], yaw_deg: -90}
  - {center: [1.4, 13.9], yaw_deg: 0}
  - {center: [3.3, 15.3], yaw_deg: 180}
  - {center: [20.8, 15.75], yaw_deg: 90}
  - {center: [20.8, 17.25], yaw_deg: -90}
  - {center: [22.2, 15.75], yaw_deg: 90}
  - {center: [22.2, 17.25], yaw_deg: -90}

targets: {count: 3, radius: 0.04}

# Both start at the south-east entrance.
robot_start: {x: 21.5, y: 2.0, yaw_deg: 180}
person_start: {x: 21.5, y: 3.0, yaw_deg: 180}
