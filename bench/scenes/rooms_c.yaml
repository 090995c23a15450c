# Room scene for the frontier benchmark (docs/detect_bench.md, "Rooms"): several small rooms
# joined by 0.9-1.2 m doorways, partitions 1.5-2 m tall, rotated desks.
name: rooms_c
description: "Cubicles and three small rooms, 15 m x 12 m"
walls:
  - {from: [0, 0], to: [15, 0], thickness: 0.12, height: 2.6}
  - {from: [15, 0], to: [15, 12], thickness: 0.12, height: 2.6}
  - {from: [15, 12], to: [0, 12], thickness: 0.12, height: 2.6}
  - {from: [0, 12], to: [0, 0], thickness: 0.12, height: 2.6}
  - {from: [0, 8], to: [1.29, 8], thickness: 0.12, height: 2.6}
  - {from: [2.31, 8], to: [4.64, 8], thickness: 0.12, height: 2.6}
  - {from: [5.76, 8], to: [8.29, 8], thickness: 0.12, height: 2.6}
  - {from: [9.31, 8], to: [10.5, 8], thickness: 0.12, height: 2.6}
  - {from: [3.5, 8], to: [3.5, 12], thickness: 0.12, height: 2.6}
  - {from: [7, 8], to: [7, 12], thickness: 0.12, height: 2.6}
  - {from: [10.5, 8], to: [10.5, 9.44], thickness: 0.12, height: 2.6}
  - {from: [10.5, 10.56], to: [10.5, 12], thickness: 0.12, height: 2.6}
desks:
  - {id: 1, center: [1.8, 1.3], yaw_deg: 0}
  - {id: 2, center: [1.8, 3.6], yaw_deg: 0}
  - {id: 3, center: [5, 1.3], yaw_deg: 20}
  - {id: 4, center: [5.2, 3.8], yaw_deg: -25}
  - {id: 5, center: [8.6, 1.4], yaw_deg: 0}
  - {id: 6, center: [8.6, 3.6], yaw_deg: 45}
  - {id: 7, center: [12.5, 1.5], yaw_deg: 90}
  - {id: 8, center: [12.8, 4.6], yaw_deg: 30}
  - {id: 9, center: [3, 6.4], yaw_deg: 0}
  - {id: 10, center: [7.4, 6.4], yaw_deg: -40}
  - {id: 11, center: [1.7, 10.6], yaw_deg: 90}
  - {id: 12, center: [5.3, 10.4], yaw_deg: 30}
  - {id: 13, center: [8.8, 10.2], yaw_deg: 0}
  - {id: 14, center: [13, 10], yaw_deg: -20}
boxes:
  - {name: partition_1, kind: partition, center: [3.4, 2.4], size: [0.08, 3.2, 1.6], yaw_deg: 0}
  - {name: partition_2, kind: partition, center: [6.9, 2.4], size: [0.08, 3.2, 1.8], yaw_deg: 0}
  - {name: partition_3, kind: partition, center: [1.8, 2.45], size: [2, 0.08, 1.5], yaw_deg: 0}
  - {name: partition_4, kind: partition, center: [10.8, 3], size: [0.08, 3.4, 2], yaw_deg: 0}
  - {name: partition_5, kind: partition, center: [5.2, 6], size: [1.6, 0.08, 1.5], yaw_deg: 0}
  - {name: shelf_1, kind: shelf, center: [14.7, 7], size: [0.4, 1.6, 1.8], yaw_deg: 0}
  - {name: cabinet_1, kind: cabinet, center: [0.4, 6], size: [0.5, 0.9, 1.1], yaw_deg: 0}
chairs:
  - {center: [1.8, 0.7], yaw_deg: 90}
  - {center: [8.6, 0.8], yaw_deg: 90}
  - {center: [3, 5.8], yaw_deg: 90}
targets:
  count: 3
robot_start: {x: 12, y: 7, yaw_deg: 180}
person_start: {x: 12.5, y: 7.5, yaw_deg: 180}
