# Two wall mirrors facing each other across a 2 m corridor (issue 15: beams that cross two mirrors
# draw images of images). The corridor is 18 m long with recessed doors on both sides, a radiator,
# and a stair hall opening off its east end; the two 1.2 m mirrors hang 1 cm proud of the walls
# (the wall is their back), the north one 0.2 m further east, so a beam near the normal bounces
# between them up to max_bounces times. The robot (Kobuki, scan plane 0.30 m) drives along the
# middle of the corridor east past the mirrors, turns on the spot and drives back to its start.
# Frames: world x east, y north, yaw CCW in degrees (docs/scene-format.md).
version: 1
seed: 20261224
noise: on

scanner:
  height: 0.30

materials:
  wall:      {kind: diffuse, albedo: 0.8, exponent: 0.5}
  door:      {kind: diffuse, albedo: 0.5, exponent: 1.0}   # painted wooden doors
  radiator:  {kind: diffuse, albedo: 0.7, exponent: 1.0}
  railing:   {kind: diffuse, albedo: 0.3, exponent: 1.0}
  mirror:    {kind: mirror}                   # defaults: peak 2.3, window 8 deg, reflectance 0.9

objects:
  # Corridor x 0..18, y 0..2: south wall with two door recesses (0.15 m), the east end wall and
  # the stair hall (x 15..18, y 2..5) opening off the north side at x 15..16.5.
  - {id: corridor-south-west, material: wall, z: [0, 2.6],
     points: [[0, 2], [0, 0], [3.0, 0], [3.0, -0.15]]}
  - {id: corridor-south-middle, material: wall, z: [0, 2.6],
     points: [[3.9, -0.15], [3.9, 0], [13.0, 0], [13.0, -0.15]]}
  - {id: corridor-south-east, material: wall, z: [0, 2.6],
     points: [[13.9, -0.15], [13.9, 0], [18, 0], [18, 5], [15, 5], [15, 2]]}
  - {id: corridor-north-west, material: wall, points: [[0, 2], [5.0, 2], [5.0, 2.15]], z: [0, 2.6]}
  - {id: corridor-north-east, material: wall, points: [[5.9, 2.15], [5.9, 2], [15, 2]], z: [0, 2.6]}
  - {id: stair-hall-south, material: wall, points: [[16.5, 2], [18, 2]], z: [0, 2.6]}
  - {id: door-south-1, material: door, points: [[3.0, -0.15], [3.9, -0.15]], z: [0, 2.0]}
  - {id: door-south-2, material: door, points: [[13.0, -0.15], [13.9, -0.15]], z: [0, 2.0]}
  - {id: door-north-1, material: door, points: [[5.0, 2.15], [5.9, 2.15]], z: [0, 2.0]}
  - {id: radiator, material: radiator, points: [[10.5, 1.99], [10.5, 1.9], [11.6, 1.9], [11.6, 1.99]],
     z: [0.15, 0.75]}
  - {id: railing, material: railing, points: [[15.6, 3.6], [17.6, 3.6]], z: [0, 1.0]}
  # The mirrors: 1.2 m wide, 0.1 .. 1.9 m high.
  - {id: mirror-south, material: mirror, points: [[8.0, 0.01], [9.2, 0.01]], z: [0.1, 1.9]}
  - {id: mirror-north, material: mirror, points: [[8.2, 1.99], [9.4, 1.99]], z: [0.1, 1.9]}

# East along y = 1 (1 m from each mirror), a half turn at x = 13.5, back west to the start.
# About 75 s.
trajectory:
  speed: 0.35       # m/s
  turn_rate: 45     # deg/s
  waypoints:
    - [1.5, 1.0, 0]
    - [13.5, 1.0, 0]
    - [13.5, 1.0, 90]
    - [13.5, 1.0, 180]
    - [1.5, 1.0, 180]
    - [1.5, 1.0, 90]
    - [1.5, 1.0, 0]
