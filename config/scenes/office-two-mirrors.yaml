# Office room with two 52 cm mirrors (issue 6, robustness: two mirrors in one room are two
# objects): the free-standing, frameless mirror of office-mirror.yaml off the east wall at an
# angle (thesis section 7.3), and a second one hung flat on the west wall. The scanner (on a
# Kobuki, scan plane 0.30 m) drives one loop around the room and returns to its start; it faces
# the west mirror squarely from across the room (going north at x = 4.7) and from 1 m (going
# back south at x = 1.0).
# Frames: world x east, y north, yaw CCW in degrees (docs/scene-format.md).
version: 1
seed: 20261214
noise: on

scanner:
  height: 0.30

materials:
  wall:      {kind: diffuse, albedo: 0.8, exponent: 0.5}
  furniture: {kind: diffuse, albedo: 0.5, exponent: 1.0}
  mirror:    {kind: mirror}                   # defaults: peak 2.3, window 8 deg, reflectance 0.9
  backing:   {kind: diffuse, albedo: 0.3, exponent: 1.0}   # painted back of the free-standing one

objects:
  - {id: room, material: wall, points: [[0, 0], [6, 0], [6, 5], [0, 5]], closed: true, z: [0, 2.6]}
  - {id: desk, material: furniture, points: [[0.2, 4.0], [1.8, 4.0], [1.8, 4.8], [0.2, 4.8]],
     closed: true, z: [0, 0.75]}
  - {id: cabinet, material: furniture,
     points: [[5.95, 0.5], [5.4, 0.5], [5.4, 2.0], [5.95, 2.0]], z: [0, 1.9]}
  - {id: pillar, material: wall, points: [[2.6, 1.9], [3.0, 1.9], [3.0, 2.3], [2.6, 2.3]],
     closed: true, z: [0, 2.6]}
  # Free-standing 52 cm mirror, centre (5.55, 3.40), 30 degrees to the east wall.
  - {id: mirror-east, material: mirror, points: [[5.42, 3.175], [5.68, 3.625]], z: [0.0, 1.2]}
  - {id: mirror-east-back, material: backing, points: [[5.4243, 3.1725], [5.6843, 3.6225]],
     z: [0.0, 1.2]}
  # 52 cm mirror hung on the west wall, 1 cm proud of it (the wall is its back), y 1.40-1.92.
  - {id: mirror-west, material: mirror, points: [[0.01, 1.40], [0.01, 1.92]], z: [0.1, 1.3]}

# One loop, counter-clockwise: east along the south side, north past the east mirror (the west
# mirror head-on across the room), west along the north side (the east mirror head-on near
# x = 4.2), back south along x = 1.0 past the west mirror at 1 m. About 64 s.
trajectory:
  speed: 0.25       # m/s
  turn_rate: 30     # deg/s
  waypoints:
    - [1.0, 0.8, 0]
    - [4.7, 0.8, 0]
    - [4.7, 0.8, 90]
    - [4.7, 3.0, 90]
    - [4.7, 3.0, 105]
    - [4.4, 4.1, 105]
    - [4.4, 4.1, 180]
    - [2.4, 4.1, 180]
    - [2.4, 4.1, -135]
    - [1.0, 2.7, -135]
    - [1.0, 2.7, -90]
    - [1.0, 0.8, -90]
    - [1.0, 0.8, 0]
