# Office with furniture, a pillar and a doorway to a hall, but no mirror and no glass (issue 6,
# robustness: a scene without mirror or glass produces no objects). Everything the Pre-Filter
# marks here (jumping edges, corners, the dark cabinet) is an artefact, so the Post-Filter must
# find no object. Frames: world x east, y north, yaw CCW in degrees (docs/scene-format.md).
version: 1
seed: 20261213
noise: on

scanner:
  height: 0.30

materials:
  wall:      {kind: diffuse, albedo: 0.8, exponent: 0.5}
  furniture: {kind: diffuse, albedo: 0.5, exponent: 1.0}
  dark:      {kind: diffuse, albedo: 0.1, exponent: 1.0}

objects:
  - {id: room-south, material: wall, points: [[3.0, 0], [0, 0], [0, 5], [7, 5], [7, 0], [3.9, 0]],
     z: [0, 2.6]}
  - {id: hall, material: wall, points: [[3.0, 0], [3.0, -2], [3.9, -2], [3.9, 0]], z: [0, 2.6]}
  - {id: desk, material: furniture, points: [[0.2, 4.0], [1.8, 4.0], [1.8, 4.8], [0.2, 4.8]],
     closed: true, z: [0, 0.75]}
  - {id: cabinet, material: dark, points: [[6.95, 0.5], [6.4, 0.5], [6.4, 2.0], [6.95, 2.0]],
     z: [0, 1.9]}
  - {id: pillar, material: wall, points: [[2.6, 1.9], [3.0, 1.9], [3.0, 2.3], [2.6, 2.3]],
     closed: true, z: [0, 2.6]}
  - {id: bin, material: furniture, points: [[5.0, 3.6], [5.3, 3.6], [5.3, 3.9], [5.0, 3.9]],
     closed: true, z: [0, 0.6]}

# One loop around the pillar, counter-clockwise, back to the start.
trajectory:
  speed: 0.3
  turn_rate: 30
  waypoints:
    - [1.0, 0.8, 0]
    - [5.5, 0.8, 0]
    - [5.5, 0.8, 90]
    - [5.5, 3.0, 90]
    - [5.5, 3.0, 180]
    - [1.2, 3.0, 180]
    - [1.2, 3.0, -90]
    - [1.2, 0.8, -90]
    - [1.2, 0.8, 0]
