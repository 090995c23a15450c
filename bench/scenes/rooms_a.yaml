# Room scene for the frontier benchmark (docs/detect_bench.md, "Rooms"): several small rooms
# joined by 0.9-1.2 m doorways, partitions 1.5-2 m tall, rotated desks.
name: rooms_a
description: "Six rooms in two rows, 16 m x 11 m"
walls:
  - {from: [0, 0], to: [16, 0], thickness: 0.12, height: 2.6}
  - {from: [16, 0], to: [16, 11], thickness: 0.12, height: 2.6}
  - {from: [16, 11], to: [0, 11], thickness: 0.12, height: 2.6}
  - {from: [0, 11], to: [0, 0], thickness: 0.12, height: 2.6}
  - {from: [5.5, 0], to: [5.5, 1.44], thickness: 0.12, height: 2.6}
  - {from: [5.5, 2.56], to: [5.5, 7.99], thickness: 0.12, height: 2.6}
  - {from: [5.5, 9.01], to: [5.5, 11], thickness: 0.12, height: 2.6}
  - {from: [11, 0], to: [11, 2.89], thickness: 0.12, height: 2.6}
  - {from: [11, 4.11], to: [11, 6.34], thickness: 0.12, height: 2.6}
  - {from: [11, 7.66], to: [11, 11], thickness: 0.12, height: 2.6}
  - {from: [0, 5.5], to: [2.24, 5.5], thickness: 0.12, height: 2.6}
  - {from: [3.36, 5.5], to: [7.79, 5.5], thickness: 0.12, height: 2.6}
  - {from: [8.81, 5.5], to: [12.84, 5.5], thickness: 0.12, height: 2.6}
  - {from: [14.16, 5.5], to: [16, 5.5], thickness: 0.12, height: 2.6}
desks:
  - {id: 1, center: [1.6, 1.4], yaw_deg: 0}
  - {id: 2, center: [3.8, 1.4], yaw_deg: 0}
  - {id: 3, center: [2.6, 3.9], yaw_deg: 30}
  - {id: 4, center: [7.2, 1.3], yaw_deg: 90}
  - {id: 5, center: [9.3, 2.6], yaw_deg: -20}
  - {id: 6, center: [7.6, 4.3], yaw_deg: 0}
  - {id: 7, center: [13, 1.5], yaw_deg: 45}
  - {id: 8, center: [14.6, 3.8], yaw_deg: 90}
  - {id: 9, center: [1.5, 7.6], yaw_deg: 90}
  - {id: 10, center: [3.6, 9.5], yaw_deg: 15}
  - {id: 11, center: [3.8, 7.2], yaw_deg: 0}
  - {id: 12, center: [7.5, 9.6], yaw_deg: 0}
  - {id: 13, center: [9.4, 7.4], yaw_deg: 60}
  - {id: 14, center: [12.6, 9.5], yaw_deg: 0}
  - {id: 15, center: [14.4, 7.4], yaw_deg: -35}
boxes:
  - {name: partition_1, kind: partition, center: [2.6, 2.6], size: [2, 0.08, 1.6], yaw_deg: 0}
  - {name: partition_2, kind: partition, center: [8.4, 8.4], size: [0.08, 2.2, 1.8], yaw_deg: 0}
  - {name: partition_3, kind: partition, center: [13, 8], size: [1.6, 0.08, 1.5], yaw_deg: 30}
  - {name: shelf_1, kind: shelf, center: [0.3, 4], size: [0.4, 1.6, 1.8], yaw_deg: 0}
  - {name: shelf_2, kind: shelf, center: [15.7, 9.6], size: [0.4, 1.4, 1.8], yaw_deg: 0}
  - {name: cabinet_1, kind: cabinet, center: [10, 0.35], size: [0.9, 0.5, 1.1], yaw_deg: 0}
chairs:
  - {center: [1.6, 0.8], yaw_deg: 90}
  - {center: [3.8, 0.8], yaw_deg: 90}
  - {center: [7.8, 1.3], yaw_deg: 180}
  - {center: [1, 7.6], yaw_deg: 0}
targets:
  count: 3
robot_start: {x: 8.2, y: 6.3, yaw_deg: 0}
person_start: {x: 8.8, y: 6, yaw_deg: 0}
