# An elevator lobby with brushed stainless steel (issue 15: shiny metal panels are specular
# reflectors, the class of mirrors, thesis 2.2 and 7.1): two elevator doors in the north wall,
# recessed 0.1 m; the west wall clad with two 1.2 m steel panels; a square column clad in steel in
# the middle of the lobby. Also a bench, a sofa, a planter and the entrance vestibule. The robot
# (Kobuki, scan plane 0.30 m) drives one loop around the column and returns to its start.
# The elevator shafts behind the doors are not modelled (nothing in them is ever in view).
# Frames: world x east, y north, yaw CCW in degrees (docs/scene-format.md).
version: 1
seed: 20261226
noise: on

scanner:
  height: 0.30

materials:
  wall:      {kind: diffuse, albedo: 0.8, exponent: 0.5}
  wood:      {kind: diffuse, albedo: 0.45, exponent: 1.0}
  fabric:    {kind: diffuse, albedo: 0.2, exponent: 0.7}   # dark sofa
  planter:   {kind: diffuse, albedo: 0.3, exponent: 1.0}
  # Brushed stainless steel: about 60 % specular reflectance in the near infrared (polished
  # aluminium, the metal default, about 80 %), a lower and wider surface-echo lobe and more
  # speckle than the defaults.
  steel:     {kind: metal, peak: 1.8, exponent: 100, echo_window_deg: 12, reflectance: 0.6,
              intensity_noise: 0.1}

objects:
  # Lobby x 0..10, y 0..6; the entrance vestibule (x 4.2..5.8, y -2..0) in the south wall.
  - {id: lobby-south-west, material: wall, points: [[4.2, 0], [0, 0], [0, 6], [3.0, 6], [3.0, 6.1]],
     z: [0, 3.0]}
  - {id: lobby-north-middle, material: wall, points: [[4.1, 6.1], [4.1, 6], [5.9, 6], [5.9, 6.1]],
     z: [0, 3.0]}
  - {id: lobby-east, material: wall, points: [[7.0, 6.1], [7.0, 6], [10, 6], [10, 0], [5.8, 0]],
     z: [0, 3.0]}
  - {id: vestibule, material: wall, points: [[4.2, 0], [4.2, -2], [5.8, -2], [5.8, 0]], z: [0, 3.0]}
  # Elevator doors, 1.1 m wide, at the back of their recesses.
  - {id: elevator-door-1, material: steel, points: [[3.0, 6.1], [4.1, 6.1]], z: [0, 2.1]}
  - {id: elevator-door-2, material: steel, points: [[5.9, 6.1], [7.0, 6.1]], z: [0, 2.1]}
  # Cladding on the west wall, 1 cm proud of it, two panels with a 1 cm joint.
  - {id: cladding-1, material: steel, points: [[0.01, 1.6], [0.01, 2.8]], z: [0, 2.4]}
  - {id: cladding-2, material: steel, points: [[0.01, 2.81], [0.01, 4.01]], z: [0, 2.4]}
  # The column, 0.5 m square, clad on all four faces (steel over concrete).
  - {id: column, material: steel, points: [[4.75, 2.75], [5.25, 2.75], [5.25, 3.25], [4.75, 3.25]],
     closed: true, z: [0, 3.0]}
  - {id: bench, material: wood, points: [[9.5, 1.0], [9.95, 1.0], [9.95, 2.8], [9.5, 2.8]],
     closed: true, z: [0, 0.45]}
  - {id: sofa, material: fabric, points: [[7.6, 5.95], [7.6, 5.1], [9.6, 5.1], [9.6, 5.95]],
     z: [0, 0.8]}
  - {id: planter, material: planter, points: [[0.3, 5.2], [0.8, 5.2], [0.8, 5.7], [0.3, 5.7]],
     closed: true, z: [0, 0.7]}

# One counter-clockwise loop around the column: east along y = 1.5, north along x = 8, west
# along y = 4.5 (the elevator doors 1.6 m to the right), south along x = 2 (the cladding 2 m to
# the right), back to the start. About 72 s.
trajectory:
  speed: 0.3        # m/s
  turn_rate: 30     # deg/s
  waypoints:
    - [2.0, 1.5, 0]
    - [8.0, 1.5, 0]
    - [8.0, 1.5, 90]
    - [8.0, 4.5, 90]
    - [8.0, 4.5, 180]
    - [2.0, 4.5, 180]
    - [2.0, 4.5, -90]
    - [2.0, 1.5, -90]
    - [2.0, 1.5, 0]
