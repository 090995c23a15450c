# lab: two rooms joined by a door opening. The west room is a laboratory with high benches, the
# east room an office with rows of desks. 12 m x 7 m overall; the inner wall at x = 6 has a 1 m
# opening between y = 3 and y = 4. The robot and the person start together in the lab.
#
# Units: metres, z up, yaw in degrees counter-clockwise from +x.
name: lab
description: "Laboratory and office joined by a door, 12 m x 7 m, 16 desks and benches"

defaults:
  desk: {size: [1.2, 0.7], top_height: 0.72, top_thickness: 0.03, leg_width: 0.05}
  wall: {thickness: 0.12, height: 2.6}

walls:
  # Outer rectangle.
  - {from: [0, 0], to: [12, 0]}
  - {from: [12, 0], to: [12, 7]}
  - {from: [12, 7], to: [0, 7]}
  - {from: [0, 7], to: [0, 0]}
  # Inner wall at x = 6 in two pieces. Walls extend by half their thickness beyond their ends,
  # so these pieces leave a clear opening from y = 3.0 to y = 4.0.
  - {from: [6, 0], to: [6, 2.94]}
  - {from: [6, 4.06], to: [6, 7]}

desks:
  # Lab (west room): an island of four benches (1.6 m x 0.8 m, 0.9 m high), back to back,
  # 0.2 m apart (as every pair of neighbouring desks in this file).
  - {id: 1, center: [2.1, 3.0], size: [1.6, 0.8], top_height: 0.9, color: [200, 200, 205]}
  - {id: 2, center: [3.9, 3.0], size: [1.6, 0.8], top_height: 0.9, color: [200, 200, 205]}
  - {id: 3, center: [2.1, 4.0], size: [1.6, 0.8], top_height: 0.9, color: [200, 200, 205]}
  - {id: 4, center: [3.9, 4.0], size: [1.6, 0.8], top_height: 0.9, color: [200, 200, 205]}
  # Lab: two benches along the south wall.
  - {id: 5, center: [1.4, 0.62], size: [1.6, 0.8], top_height: 0.9, color: [200, 200, 205]}
  - {id: 6, center: [3.4, 0.62], size: [1.6, 0.8], top_height: 0.9, color: [200, 200, 205]}
  # Office (east room): a block of 2 x 3 desks and a block of 2 x 2 desks.
  - {id: 7, center: [7.7, 1.9]}
  - {id: 8, center: [9.1, 1.9]}
  - {id: 9, center: [10.5, 1.9]}
  - {id: 10, center: [7.7, 2.8]}
  - {id: 11, center: [9.1, 2.8]}
  - {id: 12, center: [10.5, 2.8]}
  - {id: 13, center: [7.7, 4.7]}
  - {id: 14, center: [9.1, 4.7]}
  - {id: 15, center: [7.7, 5.6]}
  - {id: 16, center: [9.1, 5.6]}

boxes:
  # Lab furniture along the walls.
  - {name: lab_shelf_north, kind: shelf, center: [2.0, 6.74], size: [2.0, 0.4, 1.9]}
  - {name: fume_hood, kind: cabinet, center: [4.6, 6.59], size: [1.2, 0.7, 2.2], color: [175, 180, 185]}
  - {name: lab_shelf_west, kind: shelf, center: [0.27, 5.2], size: [1.6, 0.4, 1.9], yaw_deg: 90}
  # Office furniture.
  - {name: cabinet_east, kind: cabinet, center: [11.69, 4.6], size: [0.5, 0.9, 1.1]}
  - {name: shelf_office_north, kind: shelf, center: [10.8, 6.74], size: [1.8, 0.4, 1.8]}

chairs:
  - {center: [7.7, 1.4], yaw_deg: 90}
  - {center: [10.5, 1.4], yaw_deg: 90}
  - {center: [9.1, 3.3], yaw_deg: -90}
  - {center: [7.7, 6.1], yaw_deg: -90}
  - {center: [9.1, 4.2], yaw_deg: 90}

targets: {count: 3, radius: 0.04}

robot_start: {x: 1.2, y: 1.7, yaw_deg: 0}
person_start: {x: 0.6, y: 2.3, yaw_deg: 0}
