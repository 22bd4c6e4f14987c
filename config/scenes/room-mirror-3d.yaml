# Empty room with an unframed 60 x 40 cm mirror leaning on a door, and a second mirror (thesis
# 7.5, figure 7.13a-d, table 7.1), scanned by the spun UTM-30LX-EW (rig at 10 rpm, thesis A.2).
# The robot stands for a half turn (3 s, one sweep), drives 0.8 m at 0.1 m/s, and stands for
# another half turn in front of the second mirror. 3D format: docs/simulator-3d.md.
version: 1
dimensions: 3
seed: 20180705
noise: on

rig:
  mount: [0.0, 0.0, 0.5]      # rotation axis 0.5 m above the floor, over the robot's centre
  rpm: 10                     # thesis A.2; used when no motor drives the rig
  start_angle_deg: 0          # scan plane horizontal at t = 0
  optical_offset: [0, 0, 0]
  tilt_deg: 0

materials:
  wall:   {kind: diffuse, albedo: 0.8}
  floor:  {kind: diffuse, albedo: 0.5}
  door:   {kind: diffuse, albedo: 0.6}
  back:   {kind: diffuse, albedo: 0.3}    # a mirror's painted back
  mirror: {kind: mirror}

objects:
  # 6 x 5 m, 2.6 m high.
  - id: room
    material: wall
    box: {min: [0, 0, 0], max: [6, 5, 2.6], faces: [ceiling, x_min, x_max, y_min, y_max]}
  - id: floor
    material: floor
    box: {min: [0, 0, 0], max: [6, 5, 2.6], faces: [floor]}
  # A 0.9 x 2.0 m door in the east wall, 1 cm proud of it.
  - id: door
    material: door
    corners: [[5.99, 2.05, 0], [5.99, 2.95, 0], [5.99, 2.95, 2.0], [5.99, 2.05, 2.0]]
  # Mirror 1: 60 cm wide, 40 cm high, foot 6 cm off the door, top edge leaning on it (7.9 deg
  # from vertical). Its diffuse back 5 mm behind.
  - id: mirror-1
    material: mirror
    corners: [[5.93, 2.2, 0.005], [5.93, 2.8, 0.005], [5.985, 2.8, 0.4012], [5.985, 2.2, 0.4012]]
  - id: mirror-1-back
    material: back
    corners: [[5.935, 2.2, 0.0043], [5.935, 2.8, 0.0043], [5.99, 2.8, 0.4005], [5.99, 2.2, 0.4005]]
  # Mirror 2 (figure 7.13c), the same size, leaning on the north wall.
  - id: mirror-2
    material: mirror
    corners: [[3.5, 4.94, 0.005], [4.1, 4.94, 0.005], [4.1, 4.995, 0.4012], [3.5, 4.995, 0.4012]]
  - id: mirror-2-back
    material: back
    corners: [[3.5, 4.945, 0.0043], [4.1, 4.945, 0.0043], [4.1, 5, 0.4005], [3.5, 5, 0.4005]]

trajectory:
  # [t, x, y, yaw_deg]: the robot 3 m from the door, facing it; then 0.8 m east.
  poses:
    - [0, 3.0, 2.5, 0]
    - [3, 3.0, 2.5, 0]
    - [11, 3.8, 2.5, 0]
    - [14, 3.8, 2.5, 0]
