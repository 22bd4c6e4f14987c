# A double-sided, free-standing 1 m mirror on a stand in the middle of an open entrance hall
# (issue 15, "do no harm": a mirror seen from every side). The hall is 14 x 10 m with four
# columns, a reception desk, two benches and plant pots, and a corridor leaving east. The robot
# (Kobuki, scan plane 0.30 m) circles the mirror once at 2.3 m, so every wall part that lies in the
# mirror's shadow from one pose is seen directly from the poses on the other side of the circle.
# One mirror segment is a double-sided mirror (segments are two-sided, docs/scene-format.md).
# Frames: world x east, y north, yaw CCW in degrees (docs/scene-format.md).
version: 1
seed: 20261223
noise: on

scanner:
  height: 0.30

materials:
  wall:      {kind: diffuse, albedo: 0.8, exponent: 0.5}
  stone:     {kind: diffuse, albedo: 0.5, exponent: 0.7}   # columns
  wood:      {kind: diffuse, albedo: 0.45, exponent: 1.0}  # desk, benches
  pot:       {kind: diffuse, albedo: 0.25, exponent: 1.0}  # dark plant pots
  frame:     {kind: diffuse, albedo: 0.2, exponent: 1.0}   # black metal posts of the stand
  mirror:    {kind: mirror}                   # defaults: peak 2.3, window 8 deg, reflectance 0.9

objects:
  # Hall x 0..14, y 0..10; the corridor leaves through the east wall (y 4..6) to x = 20.
  - {id: hall, material: wall,
     points: [[14, 4], [14, 0], [0, 0], [0, 10], [14, 10], [14, 6]], z: [0, 3.5]}
  - {id: corridor-east, material: wall, points: [[14, 4], [20, 4], [20, 6], [14, 6]], z: [0, 2.6]}
  - {id: column-sw, material: stone, points: [[3.3, 2.3], [3.7, 2.3], [3.7, 2.7], [3.3, 2.7]],
     closed: true, z: [0, 3.5]}
  - {id: column-se, material: stone, points: [[10.3, 2.3], [10.7, 2.3], [10.7, 2.7], [10.3, 2.7]],
     closed: true, z: [0, 3.5]}
  - {id: column-nw, material: stone, points: [[3.3, 7.3], [3.7, 7.3], [3.7, 7.7], [3.3, 7.7]],
     closed: true, z: [0, 3.5]}
  - {id: column-ne, material: stone, points: [[10.3, 7.3], [10.7, 7.3], [10.7, 7.7], [10.3, 7.7]],
     closed: true, z: [0, 3.5]}
  # Reception desk against the north wall, 4 m long, 0.7 m deep.
  - {id: reception, material: wood, points: [[5.0, 9.95], [5.0, 9.2], [9.0, 9.2], [9.0, 9.95]],
     z: [0, 1.1]}
  # Two benches (0.45 m high) along the south wall.
  - {id: bench-west, material: wood, points: [[4.5, 0.5], [6.3, 0.5], [6.3, 0.95], [4.5, 0.95]],
     closed: true, z: [0, 0.45]}
  - {id: bench-east, material: wood, points: [[7.7, 0.5], [9.5, 0.5], [9.5, 0.95], [7.7, 0.95]],
     closed: true, z: [0, 0.45]}
  # Plant pots, 0.5 m across (octagons).
  - {id: pot-nw, material: pot, closed: true, z: [0, 0.6],
     points: [[1.75, 8.6], [1.68, 8.78], [1.5, 8.85], [1.32, 8.78], [1.25, 8.6], [1.32, 8.42],
              [1.5, 8.35], [1.68, 8.42]]}
  - {id: pot-se, material: pot, closed: true, z: [0, 0.6],
     points: [[12.75, 1.4], [12.68, 1.58], [12.5, 1.65], [12.32, 1.58], [12.25, 1.4], [12.32, 1.22],
              [12.5, 1.15], [12.68, 1.22]]}
  # The mirror: 1.0 m wide, centre (7, 5), 20 degrees from the x axis, reflective on both faces,
  # held at its ends by two 4 cm posts of the stand.
  - {id: mirror, material: mirror, points: [[6.530, 4.829], [7.470, 5.171]], z: [0.05, 1.85]}
  - {id: post-west, material: frame, closed: true, z: [0, 1.9],
     points: [[6.491, 4.802], [6.531, 4.802], [6.531, 4.842], [6.491, 4.842]]}
  - {id: post-east, material: frame, closed: true, z: [0, 1.9],
     points: [[7.469, 5.158], [7.509, 5.158], [7.509, 5.198], [7.469, 5.198]]}

# One counter-clockwise circle of radius 2.3 m around the mirror (16 legs), facing along the
# path, back to the start (loop closure, thesis A.4). About 50 s.
trajectory:
  speed: 0.3        # m/s
  turn_rate: 30     # deg/s
  waypoints:
    - [4.700, 5.000, -90.0]
    - [4.875, 4.120, -67.5]
    - [5.374, 3.374, -45.0]
    - [6.120, 2.875, -22.5]
    - [7.000, 2.700, 0.0]
    - [7.880, 2.875, 22.5]
    - [8.626, 3.374, 45.0]
    - [9.125, 4.120, 67.5]
    - [9.300, 5.000, 90.0]
    - [9.125, 5.880, 112.5]
    - [8.626, 6.626, 135.0]
    - [7.880, 7.125, 157.5]
    - [7.000, 7.300, 180.0]
    - [6.120, 7.125, -157.5]
    - [5.374, 6.626, -135.0]
    - [4.875, 5.880, -112.5]
    - [4.700, 5.000, -90.0]
