# A flat's living room and hallway with no mirror, no glass and no shiny metal (issue 15: a scene
# with no reflectors, unlike plain-office in its geometry): a 5.5 x 4.2 m living room with a
# dark sofa, an armchair, a coffee table and a dining table on legs, a bookshelf, a TV
# sideboard and a plant; a 1.5 m wide hallway behind a 0.9 m door, with recessed doors and a shoe
# cabinet, ending at the front door. Thin legs, dark fabric and door recesses are what a
# Pre-Filter may mistake; the Post-Filter must find no object.
# Frames: world x east, y north, yaw CCW in degrees (docs/scene-format.md).
version: 1
seed: 20261227
noise: on

scanner:
  height: 0.30

materials:
  wall:      {kind: diffuse, albedo: 0.8, exponent: 0.5}
  wood:      {kind: diffuse, albedo: 0.45, exponent: 1.0}
  fabric:    {kind: diffuse, albedo: 0.08, exponent: 0.7}  # black sofa and armchair
  door:      {kind: diffuse, albedo: 0.6, exponent: 1.0}
  planter:   {kind: diffuse, albedo: 0.3, exponent: 1.0}

objects:
  # Living room x 0..5.5, y 0..4.2; the door to the hallway in its east wall (y 0.5 .. 1.4).
  - {id: living-room, material: wall, z: [0, 2.5],
     points: [[5.5, 0.5], [5.5, 0], [0, 0], [0, 4.2], [5.5, 4.2], [5.5, 1.4]]}
  # Hallway x 5.62..10, y 0.3..1.8 (the wall between is 12 cm thick), front door at x = 10.
  - {id: hallway-south, material: wall, z: [0, 2.5],
     points: [[5.5, 0.5], [5.62, 0.5], [5.62, 0.3], [8.2, 0.3], [8.2, 0.25]]}
  - {id: bedroom-door, material: door, points: [[8.2, 0.25], [9.0, 0.25]], z: [0, 2.0]}
  - {id: hallway-east, material: wall, z: [0, 2.5],
     points: [[9.0, 0.25], [9.0, 0.3], [10, 0.3]]}
  - {id: front-door, material: door, points: [[10, 0.3], [10, 1.8]], z: [0, 2.0]}
  - {id: hallway-north, material: wall, z: [0, 2.5],
     points: [[10, 1.8], [7.7, 1.8], [7.7, 1.85]]}
  - {id: bathroom-door, material: door, points: [[7.7, 1.85], [6.9, 1.85]], z: [0, 2.0]}
  - {id: hallway-north-west, material: wall, z: [0, 2.5],
     points: [[6.9, 1.85], [6.9, 1.8], [5.62, 1.8], [5.62, 1.4], [5.5, 1.4]]}
  - {id: shoe-cabinet, material: wood, points: [[6.0, 0.3], [6.0, 0.65], [7.0, 0.65], [7.0, 0.3]],
     z: [0, 1.0]}
  # Living room furniture.
  - {id: sofa, material: fabric, points: [[1.0, 4.15], [1.0, 3.3], [3.2, 3.3], [3.2, 4.15]],
     z: [0, 0.85]}
  - {id: armchair, material: fabric, closed: true, z: [0, 0.85],
     points: [[3.6, 3.35], [4.4, 3.35], [4.4, 4.15], [3.6, 4.15]]}
  - {id: coffee-leg-sw, material: wood, closed: true, z: [0, 0.45],
     points: [[2.2, 2.0], [2.25, 2.0], [2.25, 2.05], [2.2, 2.05]]}
  - {id: coffee-leg-se, material: wood, closed: true, z: [0, 0.45],
     points: [[3.15, 2.0], [3.2, 2.0], [3.2, 2.05], [3.15, 2.05]]}
  - {id: coffee-leg-ne, material: wood, closed: true, z: [0, 0.45],
     points: [[3.15, 2.45], [3.2, 2.45], [3.2, 2.5], [3.15, 2.5]]}
  - {id: coffee-leg-nw, material: wood, closed: true, z: [0, 0.45],
     points: [[2.2, 2.45], [2.25, 2.45], [2.25, 2.5], [2.2, 2.5]]}
  - {id: bookshelf, material: wood, points: [[0.05, 1.2], [0.4, 1.2], [0.4, 2.8], [0.05, 2.8]],
     z: [0, 2.0]}
  - {id: tv-sideboard, material: wood, points: [[1.5, 0.05], [1.5, 0.45], [3.3, 0.45], [3.3, 0.05]],
     z: [0, 0.5]}
  - {id: plant, material: planter, closed: true, z: [0, 0.5],
     points: [[5.25, 3.7], [5.2, 3.82], [5.08, 3.87], [4.96, 3.82], [4.91, 3.7], [4.96, 3.58],
              [5.08, 3.53], [5.2, 3.58]]}
  # Dining table (1.2 x 0.8 m) on 4 cm legs by the east wall,.
  - {id: dining-leg-1, material: wood, closed: true, z: [0, 0.75],
     points: [[4.3, 2.0], [4.34, 2.0], [4.34, 2.04], [4.3, 2.04]]}
  - {id: dining-leg-2, material: wood, closed: true, z: [0, 0.75],
     points: [[5.06, 2.0], [5.1, 2.0], [5.1, 2.04], [5.06, 2.04]]}
  - {id: dining-leg-3, material: wood, closed: true, z: [0, 0.75],
     points: [[5.06, 3.16], [5.1, 3.16], [5.1, 3.2], [5.06, 3.2]]}
  - {id: dining-leg-4, material: wood, closed: true, z: [0, 0.75],
     points: [[4.3, 3.16], [4.34, 3.16], [4.34, 3.2], [4.3, 3.2]]}

# A loop in the living room and out to the front door: east along y = 1.05 through the door to
# x = 9, a half turn, back to x = 3.7, north, west along y = 2.9 past the coffee table, south to
# the start. About 80 s.
trajectory:
  speed: 0.35       # m/s
  turn_rate: 30     # deg/s
  waypoints:
    - [1.2, 1.05, 0]
    - [9.0, 1.05, 0]
    - [9.0, 1.05, 90]
    - [9.0, 1.05, 180]
    - [3.7, 1.05, 180]
    - [3.7, 1.05, 90]
    - [3.7, 2.9, 90]
    - [3.7, 2.9, 180]
    - [1.2, 2.9, 180]
    - [1.2, 2.9, -90]
    - [1.2, 1.05, -90]
    - [1.2, 1.05, 0]
