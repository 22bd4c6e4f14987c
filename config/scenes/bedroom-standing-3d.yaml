# A bedroom, 4.5 x 4 m and 2.6 m high, with a full-length mirror on a wardrobe door and another
# hung on the north wall, scanned by the spun UTM-30LX-EW (rig at 10 rpm, thesis A.2). The robot
# stands for a half turn (3 s), drives 0.8 m north in 8 s to where it faces both mirrors along
# their normals (2.25 m and 2.15 m away), and then stands still for 10 minutes with
# the rig turning (issue 15: a robot that stands still keeps the map it had; with `--once` the
# simulator ends after the hold, at 611 s). Also a bed, a desk and a chest of drawers.
# 3D format: docs/simulator-3d.md.
version: 1
dimensions: 3
seed: 20261228
noise: on

rig:
  mount: [0.0, 0.0, 0.5]      # rotation axis 0.5 m above the floor, over the robot's centre
  rpm: 10                     # thesis A.2; used when no motor drives the rig
  start_angle_deg: 0          # scan plane horizontal at t = 0
  optical_offset: [0, 0, 0]
  tilt_deg: 0

materials:
  wall:   {kind: diffuse, albedo: 0.8}
  floor:  {kind: diffuse, albedo: 0.35}   # wooden floor
  wood:   {kind: diffuse, albedo: 0.5}    # wardrobe, desk, drawers
  linen:  {kind: diffuse, albedo: 0.7}    # the bed
  mirror: {kind: mirror}

objects:
  - id: room
    material: wall
    box: {min: [0, 0, 0], max: [4.5, 4, 2.6], faces: [ceiling, x_min, x_max, y_min, y_max]}
  - id: floor
    material: floor
    box: {min: [0, 0, 0], max: [4.5, 4, 2.6], faces: [floor]}
  # Wardrobe against the west wall: 0.6 m deep, 2.0 m wide, 2.2 m high.
  - id: wardrobe
    material: wood
    box: {min: [0, 0.5, 0], max: [0.6, 2.5, 2.2], faces: [ceiling, x_max, y_min, y_max]}
  # Full-length mirror on the wardrobe's door, 0.5 x 1.5 m, 5 mm proud (the door is its back).
  - id: mirror-wardrobe
    material: mirror
    corners: [[0.605, 1.6, 0.3], [0.605, 2.1, 0.3], [0.605, 2.1, 1.8], [0.605, 1.6, 1.8]]
  # A full-length 0.5 x 1.2 m mirror hung on the north wall, 1 cm proud of it, 0.25 m off the floor.
  - id: mirror-wall
    material: mirror
    corners: [[2.6, 3.99, 0.25], [3.1, 3.99, 0.25], [3.1, 3.99, 1.45], [2.6, 3.99, 1.45]]
  # Bed in the south-east corner, 1.2 x 2.0 m, 0.5 m high.
  - id: bed
    material: linen
    box: {min: [3.3, 0, 0], max: [4.5, 2.0, 0.5], faces: [ceiling, x_min, y_max]}
  # Desk by the north wall: a 1.2 x 0.6 m top at 0.72-0.75 m on a drawer pedestal.
  - id: desk-top
    material: wood
    box: {min: [1.0, 3.4, 0.72], max: [2.2, 4.0, 0.75], faces: [ceiling, floor, x_min, x_max, y_min]}
  - id: desk-pedestal
    material: wood
    box: {min: [1.8, 3.45, 0], max: [2.2, 4.0, 0.72], faces: [x_min, x_max, y_min]}
  # Chest of drawers by the east wall, north of the bed.
  - id: drawers
    material: wood
    box: {min: [4.0, 2.6, 0], max: [4.5, 3.6, 0.9], faces: [ceiling, x_min, y_min, y_max]}

trajectory:
  # [t, x, y, yaw_deg]: a half turn at the start, 0.8 m north at 0.1 m/s, then 10 minutes
  # standing still.
  poses:
    - [0, 2.85, 1.05, 90]
    - [3, 2.85, 1.05, 90]
    - [11, 2.85, 1.85, 90]
    - [611, 2.85, 1.85, 90]
