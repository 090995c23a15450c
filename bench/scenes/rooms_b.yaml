# Room scene for the frontier benchmark (docs/detect_bench.md, "Rooms"): several small rooms
# joined by 0.9-1.2 m doorways, partitions 1.5-2 m tall, rotated desks.
name: rooms_b
description: "A corridor with seven rooms, 18 m x 13 m"
walls:
  - {from: [0, 0], to: [18, 0], thickness: 0.12, height: 2.6}
  - {from: [18, 0], to: [18, 13], thickness: 0.12, height: 2.6}
  - {from: [18, 13], to: [0, 13], thickness: 0.12, height: 2.6}
  - {from: [0, 13], to: [0, 0], thickness: 0.12, height: 2.6}
  - {from: [0, 5.8], to: [1.64, 5.8], thickness: 0.12, height: 2.6}
  - {from: [2.76, 5.8], to: [6.29, 5.8], thickness: 0.12, height: 2.6}
  - {from: [7.31, 5.8], to: [10.59, 5.8], thickness: 0.12, height: 2.6}
  - {from: [11.81, 5.8], to: [15.04, 5.8], thickness: 0.12, height: 2.6}
  - {from: [16.16, 5.8], to: [18, 5.8], thickness: 0.12, height: 2.6}
  - {from: [0, 7.2], to: [2.34, 7.2], thickness: 0.12, height: 2.6}
  - {from: [3.66, 7.2], to: [8.49, 7.2], thickness: 0.12, height: 2.6}
  - {from: [9.51, 7.2], to: [14.44, 7.2], thickness: 0.12, height: 2.6}
  - {from: [15.56, 7.2], to: [18, 7.2], thickness: 0.12, height: 2.6}
  - {from: [4.5, 0], to: [4.5, 5.8], thickness: 0.12, height: 2.6}
  - {from: [9, 0], to: [9, 1.99], thickness: 0.12, height: 2.6}
  - {from: [9, 3.01], to: [9, 5.8], thickness: 0.12, height: 2.6}
  - {from: [13.5, 0], to: [13.5, 5.8], thickness: 0.12, height: 2.6}
  - {from: [6, 7.2], to: [6, 9.44], thickness: 0.12, height: 2.6}
  - {from: [6, 10.56], to: [6, 13], thickness: 0.12, height: 2.6}
  - {from: [12, 7.2], to: [12, 13], thickness: 0.12, height: 2.6}
desks:
  - {id: 1, center: [1.5, 1.2], yaw_deg: 0}
  - {id: 2, center: [3.2, 3.5], yaw_deg: 25}
  - {id: 3, center: [6.5, 1.2], yaw_deg: 90}
  - {id: 4, center: [7.8, 3.6], yaw_deg: -30}
  - {id: 5, center: [10.8, 1.4], yaw_deg: 0}
  - {id: 6, center: [12, 3.8], yaw_deg: 40}
  - {id: 7, center: [15.2, 1.2], yaw_deg: 0}
  - {id: 8, center: [16.6, 3.4], yaw_deg: 90}
  - {id: 9, center: [1.8, 9.2], yaw_deg: 0}
  - {id: 10, center: [3.8, 11.8], yaw_deg: -15}
  - {id: 11, center: [8, 9.5], yaw_deg: 35}
  - {id: 12, center: [10.3, 11.6], yaw_deg: 0}
  - {id: 13, center: [14, 9], yaw_deg: 90}
  - {id: 14, center: [16.2, 11.5], yaw_deg: 20}
  - {id: 15, center: [16.4, 8.8], yaw_deg: 0}
boxes:
  - {name: partition_1, kind: partition, center: [3, 2.2], size: [1.4, 0.08, 1.7], yaw_deg: 0}
  - {name: partition_2, kind: partition, center: [11.2, 2.6], size: [0.08, 1.6, 1.5], yaw_deg: 0}
  - {name: partition_3, kind: partition, center: [9, 10.8], size: [1.8, 0.08, 2], yaw_deg: -20}
  - {name: partition_4, kind: partition, center: [15.2, 10.2], size: [1.6, 0.08, 1.6], yaw_deg: 0}
  - {name: shelf_1, kind: shelf, center: [0.3, 4.3], size: [0.4, 1.6, 1.8], yaw_deg: 0}
  - {name: shelf_2, kind: shelf, center: [17.7, 12], size: [0.4, 1.4, 1.8], yaw_deg: 0}
chairs:
  - {center: [1.5, 0.6], yaw_deg: 90}
  - {center: [10.8, 0.8], yaw_deg: 90}
  - {center: [1.8, 8.6], yaw_deg: 90}
targets:
  count: 3
robot_start: {x: 9, y: 6.5, yaw_deg: 0}
person_start: {x: 9.6, y: 6.5, yaw_deg: 180}
