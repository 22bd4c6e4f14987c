# Corridor with a glass facade and a room behind it, and a laboratory with a 52 cm mirror leaning
# on a cabinet (thesis section 7.4, fig. 7.11/7.12). One loop: along the corridor past the glass,
# through the lab door, around the lab past the mirror, and back along the corridor to the start.
# Frames: world x east, y north, yaw CCW in degrees (docs/scene-format.md).
version: 1
seed: 20170412
noise: on

scanner:
  height: 0.30

materials:
  wall:      {kind: diffuse, albedo: 0.8, exponent: 0.5}
  frame:     {kind: diffuse, albedo: 0.4, exponent: 1.0}   # grey facade mullions
  furniture: {kind: diffuse, albedo: 0.5, exponent: 1.0}
  glass:     {kind: glass}                    # defaults: peak 0.03, window 3 deg, transmittance 0.92
  mirror:    {kind: mirror}

objects:
  # Corridor x 0..14, y 0..2. South wall with the lab door (x 9..10); north side: glass x 2..8.
  - {id: corridor-south-west, material: wall, points: [[0, 2], [0, 0], [9, 0]], z: [0, 2.6]}
  - {id: corridor-south-east, material: wall, points: [[10, 0], [14, 0], [14, 2]], z: [0, 2.6]}
  - {id: corridor-north-west, material: wall, points: [[0, 2], [2, 2]], z: [0, 2.6]}
  - {id: corridor-north-east, material: wall, points: [[8, 2], [14, 2]], z: [0, 2.6]}
  - {id: facade-1, material: glass, points: [[2.05, 2], [3.475, 2]], z: [0, 2.6]}
  - {id: facade-2, material: glass, points: [[3.525, 2], [4.975, 2]], z: [0, 2.6]}
  - {id: facade-3, material: glass, points: [[5.025, 2], [6.475, 2]], z: [0, 2.6]}
  - {id: facade-4, material: glass, points: [[6.525, 2], [7.95, 2]], z: [0, 2.6]}
  - {id: mullion-1, material: frame, points: [[2.0, 2.0], [2.05, 2.0], [2.05, 2.05], [2.0, 2.05]], closed: true}
  - {id: mullion-2, material: frame, points: [[3.475, 1.975], [3.525, 1.975], [3.525, 2.025], [3.475, 2.025]], closed: true}
  - {id: mullion-3, material: frame, points: [[4.975, 1.975], [5.025, 1.975], [5.025, 2.025], [4.975, 2.025]], closed: true}
  - {id: mullion-4, material: frame, points: [[6.475, 1.975], [6.525, 1.975], [6.525, 2.025], [6.475, 2.025]], closed: true}
  - {id: mullion-5, material: frame, points: [[7.95, 2.0], [8.0, 2.0], [8.0, 2.05], [7.95, 2.05]], closed: true}
  # Room behind the glass (x 2..8, y 2..6) with a shelf and a table.
  - {id: room-walls, material: wall, points: [[2, 2], [2, 6], [8, 6], [8, 2]], z: [0, 2.6]}
  - {id: room-shelf, material: furniture, points: [[2.5, 5.95], [2.5, 5.5], [5.0, 5.5], [5.0, 5.95]]}
  - {id: room-table, material: furniture, points: [[5.8, 3.6], [7.0, 3.6], [7.0, 4.4], [5.8, 4.4]],
     closed: true, z: [0, 0.75]}
  # Lab south of the corridor (x 6..13, y -5..0); its north wall is the corridor's south wall.
  - {id: lab-walls, material: wall, points: [[6, 0], [6, -5], [13, -5], [13, 0]], z: [0, 2.6]}
  - {id: lab-table, material: furniture, points: [[7.5, -3.8], [9.0, -3.8], [9.0, -2.8], [7.5, -2.8]],
     closed: true, z: [0, 0.75]}
  - {id: cabinet, material: furniture, points: [[12.95, -3.5], [11.8, -3.5], [11.8, -1.5], [12.95, -1.5]],
     z: [0, 2.0]}
  # 52 cm mirror leaning on the cabinet's west face, 3 cm in front of it at scan height.
  - {id: mirror, material: mirror, points: [[11.77, -2.76], [11.77, -2.24]], z: [0, 1.5]}

# About 100 s: east along the corridor (glass 1 m to the left), south through the door, a loop in
# the lab (passing the mirror 1 m away), back north and west to the start.
trajectory:
  speed: 0.35       # m/s
  turn_rate: 45     # deg/s
  waypoints:
    - [1.0, 1.0, 0]
    - [9.5, 1.0, 0]
    - [9.5, 1.0, -90]
    - [9.5, -4.2, -90]
    - [9.5, -4.2, 0]
    - [10.8, -4.2, 0]
    - [10.8, -4.2, 90]
    - [10.8, -1.2, 90]
    - [10.8, -1.2, 180]
    - [9.5, -1.2, 180]
    - [9.5, -1.2, 90]
    - [9.5, 1.0, 90]
    - [9.5, 1.0, 180]
    - [1.0, 1.0, 180]
    - [1.0, 1.0, 0]
