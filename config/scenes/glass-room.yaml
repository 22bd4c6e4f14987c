# A glass-walled meeting room (4 x 3 m, frameless panes between aluminium posts and mullions)
# standing inside a 12 x 9 m open-plan office (issue 15: glass seen from every side, and what
# lies behind it). Inside the meeting room: a table on four legs, four office chairs (their gas
# columns cut the scan plane) and a low sideboard; outside: desks with drawer pedestals, filing
# cabinets, a pillar and a kitchenette. The robot (Kobuki, scan plane 0.30 m) drives one loop
# around the meeting room, 1 m off its glass, and returns to its start.
# Frames: world x east, y north, yaw CCW in degrees (docs/scene-format.md).
version: 1
seed: 20261225
noise: on

scanner:
  height: 0.30

materials:
  wall:      {kind: diffuse, albedo: 0.8, exponent: 0.5}
  frame:     {kind: diffuse, albedo: 0.4, exponent: 1.0}   # anodised aluminium posts (matt)
  furniture: {kind: diffuse, albedo: 0.5, exponent: 1.0}
  dark:      {kind: diffuse, albedo: 0.12, exponent: 1.0}  # black chair columns
  glass:     {kind: glass}                    # defaults: peak 0.03, window 3 deg, transmittance 0.92

objects:
  # The office, x 0..12, y 0..9, with the door to the stairs in the south wall (x 10.5 .. 11.5).
  - {id: office, material: wall, points: [[10.5, 0], [0, 0], [0, 9], [12, 9], [12, 0], [11.5, 0]],
     z: [0, 2.8]}
  - {id: stairs-lobby, material: wall, points: [[10.5, 0], [10.5, -1.5], [11.5, -1.5], [11.5, 0]],
     z: [0, 2.8]}
  - {id: pillar, material: wall, points: [[9.8, 4.3], [10.2, 4.3], [10.2, 4.7], [9.8, 4.7]],
     closed: true, z: [0, 2.8]}
  # Desks along the west wall: only their drawer pedestals (0.4 x 0.6 m) reach the scan plane.
  - {id: pedestal-1, material: furniture, points: [[0.05, 1.0], [0.65, 1.0], [0.65, 1.4], [0.05, 1.4]],
     closed: true, z: [0, 0.7]}
  - {id: pedestal-2, material: furniture, points: [[0.05, 2.6], [0.65, 2.6], [0.65, 3.0], [0.05, 3.0]],
     closed: true, z: [0, 0.7]}
  - {id: pedestal-3, material: furniture, points: [[0.05, 4.2], [0.65, 4.2], [0.65, 4.6], [0.05, 4.6]],
     closed: true, z: [0, 0.7]}
  - {id: pedestal-4, material: furniture, points: [[0.05, 5.8], [0.65, 5.8], [0.65, 6.2], [0.05, 6.2]],
     closed: true, z: [0, 0.7]}
  # Filing cabinets against the east wall, a kitchenette counter in the north-west corner.
  - {id: filing-cabinets, material: furniture,
     points: [[11.95, 6.0], [11.4, 6.0], [11.4, 8.0], [11.95, 8.0]], z: [0, 1.3]}
  - {id: kitchenette, material: furniture,
     points: [[0.05, 7.4], [1.8, 7.4], [1.8, 8.95]], z: [0, 0.9]}
  # The meeting room: x 4..8, y 3..6, glass on all four sides.
  - {id: pane-south-1, material: glass, points: [[4.05, 3.0], [4.975, 3.0]], z: [0, 2.7]}
  - {id: pane-south-2, material: glass, points: [[5.025, 3.0], [5.975, 3.0]], z: [0, 2.7]}
  - {id: pane-south-3, material: glass, points: [[6.025, 3.0], [6.975, 3.0]], z: [0, 2.7]}
  - {id: pane-south-4, material: glass, points: [[7.025, 3.0], [7.95, 3.0]], z: [0, 2.7]}
  - {id: pane-north-1, material: glass, points: [[4.05, 6.0], [4.975, 6.0]], z: [0, 2.7]}
  - {id: pane-north-2, material: glass, points: [[5.025, 6.0], [5.975, 6.0]], z: [0, 2.7]}
  - {id: pane-north-3, material: glass, points: [[6.025, 6.0], [6.975, 6.0]], z: [0, 2.7]}
  - {id: pane-north-4, material: glass, points: [[7.025, 6.0], [7.95, 6.0]], z: [0, 2.7]}
  - {id: pane-west-1, material: glass, points: [[4.0, 3.05], [4.0, 3.975]], z: [0, 2.7]}
  - {id: pane-west-2, material: glass, points: [[4.0, 4.025], [4.0, 4.975]], z: [0, 2.7]}
  - {id: pane-west-3, material: glass, points: [[4.0, 5.025], [4.0, 5.95]], z: [0, 2.7]}
  - {id: pane-east-1, material: glass, points: [[8.0, 3.05], [8.0, 3.975]], z: [0, 2.7]}
  - {id: pane-east-2, material: glass, points: [[8.0, 4.025], [8.0, 4.975]], z: [0, 2.7]}
  - {id: pane-east-3, material: glass, points: [[8.0, 5.025], [8.0, 5.95]], z: [0, 2.7]}
  - {id: mullion-s5, material: frame, closed: true, points: [[4.975, 2.975], [5.025, 2.975], [5.025, 3.025], [4.975, 3.025]]}
  - {id: mullion-s6, material: frame, closed: true, points: [[5.975, 2.975], [6.025, 2.975], [6.025, 3.025], [5.975, 3.025]]}
  - {id: mullion-s7, material: frame, closed: true, points: [[6.975, 2.975], [7.025, 2.975], [7.025, 3.025], [6.975, 3.025]]}
  - {id: mullion-n5, material: frame, closed: true, points: [[4.975, 5.975], [5.025, 5.975], [5.025, 6.025], [4.975, 6.025]]}
  - {id: mullion-n6, material: frame, closed: true, points: [[5.975, 5.975], [6.025, 5.975], [6.025, 6.025], [5.975, 6.025]]}
  - {id: mullion-n7, material: frame, closed: true, points: [[6.975, 5.975], [7.025, 5.975], [7.025, 6.025], [6.975, 6.025]]}
  - {id: mullion-w4, material: frame, closed: true, points: [[3.975, 3.975], [4.025, 3.975], [4.025, 4.025], [3.975, 4.025]]}
  - {id: mullion-w5, material: frame, closed: true, points: [[3.975, 4.975], [4.025, 4.975], [4.025, 5.025], [3.975, 5.025]]}
  - {id: mullion-e4, material: frame, closed: true, points: [[7.975, 3.975], [8.025, 3.975], [8.025, 4.025], [7.975, 4.025]]}
  - {id: mullion-e5, material: frame, closed: true, points: [[7.975, 4.975], [8.025, 4.975], [8.025, 5.025], [7.975, 5.025]]}
  - {id: post-sw, material: frame, closed: true, points: [[3.95, 2.95], [4.05, 2.95], [4.05, 3.05], [3.95, 3.05]]}
  - {id: post-se, material: frame, closed: true, points: [[7.95, 2.95], [8.05, 2.95], [8.05, 3.05], [7.95, 3.05]]}
  - {id: post-ne, material: frame, closed: true, points: [[7.95, 5.95], [8.05, 5.95], [8.05, 6.05], [7.95, 6.05]]}
  - {id: post-nw, material: frame, closed: true, points: [[3.95, 5.95], [4.05, 5.95], [4.05, 6.05], [3.95, 6.05]]}
  # Inside: a 2.4 x 1.0 m table on four 6 cm legs, four chairs, a sideboard on the north side.
  - {id: table-leg-sw, material: furniture, closed: true, z: [0, 0.72],
     points: [[4.86, 4.06], [4.92, 4.06], [4.92, 4.12], [4.86, 4.12]]}
  - {id: table-leg-se, material: furniture, closed: true, z: [0, 0.72],
     points: [[7.08, 4.06], [7.14, 4.06], [7.14, 4.12], [7.08, 4.12]]}
  - {id: table-leg-ne, material: furniture, closed: true, z: [0, 0.72],
     points: [[7.08, 4.88], [7.14, 4.88], [7.14, 4.94], [7.08, 4.94]]}
  - {id: table-leg-nw, material: furniture, closed: true, z: [0, 0.72],
     points: [[4.86, 4.88], [4.92, 4.88], [4.92, 4.94], [4.86, 4.94]]}
  - {id: chair-1, material: dark, closed: true, z: [0, 0.45],
     points: [[5.37, 3.57], [5.43, 3.57], [5.43, 3.63], [5.37, 3.63]]}
  - {id: chair-2, material: dark, closed: true, z: [0, 0.45],
     points: [[6.57, 3.57], [6.63, 3.57], [6.63, 3.63], [6.57, 3.63]]}
  - {id: chair-3, material: dark, closed: true, z: [0, 0.45],
     points: [[5.37, 5.37], [5.43, 5.37], [5.43, 5.43], [5.37, 5.43]]}
  - {id: chair-4, material: dark, closed: true, z: [0, 0.45],
     points: [[6.57, 5.37], [6.63, 5.37], [6.63, 5.43], [6.57, 5.43]]}
  - {id: sideboard, material: furniture, closed: true, z: [0, 0.8],
     points: [[4.6, 5.5], [6.0, 5.5], [6.0, 5.9], [4.6, 5.9]]}

# One counter-clockwise loop around the meeting room, 1 m off its glass: east along y = 2, north
# along x = 9, west along y = 7, south along x = 3, back to the start. About 75 s.
trajectory:
  speed: 0.35       # m/s
  turn_rate: 30     # deg/s
  waypoints:
    - [4.0, 2.0, 0]
    - [9.0, 2.0, 0]
    - [9.0, 2.0, 90]
    - [9.0, 7.0, 90]
    - [9.0, 7.0, 180]
    - [3.0, 7.0, 180]
    - [3.0, 7.0, -90]
    - [3.0, 2.0, -90]
    - [3.0, 2.0, 0]
    - [4.0, 2.0, 0]
