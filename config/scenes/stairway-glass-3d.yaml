# Stairway with a glass facade of two 88 x 198 cm glass doors (thesis 7.5, figure 7.13e-f,
# table 7.2), scanned by the spun UTM-30LX-EW (rig at 10 rpm, thesis A.2). The robot stands on the
# landing facing the doors (the perpendicular beam hits them in front of it), stands for a half
# turn (3 s), creeps 0.6 m towards the doors at 0.1 m/s and stands for 4 s (13 s in all).
# Behind the doors: a corridor with a cabinet. A flight of ten steps rises behind the robot.
# 3D format: docs/simulator-3d.md.
version: 1
dimensions: 3
seed: 20180706
noise: on

rig:
  mount: [0.0, 0.0, 0.5]
  rpm: 10
  start_angle_deg: 0
  optical_offset: [0, 0, 0]
  tilt_deg: 0

materials:
  wall:  {kind: diffuse, albedo: 0.8}
  floor: {kind: diffuse, albedo: 0.4}
  stone: {kind: diffuse, albedo: 0.5}    # the steps
  wood:  {kind: diffuse, albedo: 0.6}
  glass: {kind: glass}

objects:
  # The stairwell and the corridor behind the facade: x -3..8 m, y 0..3 m, 3.4 m high.
  - id: stairwell
    material: wall
    box: {min: [-3, 0, 0], max: [8, 3, 3.4], faces: [ceiling, x_min, x_max, y_min, y_max]}
  - id: floor
    material: floor
    box: {min: [-3, 0, 0], max: [8, 3, 3.4], faces: [floor]}
  # Ten steps (rise 0.17 m, run 0.29 m) up towards -x from x = 0.8, then the upper landing.
  - id: stairs
    material: stone
    faces:
      - [[0.8, 0, 0], [0.8, 3, 0], [0.8, 3, 0.17], [0.8, 0, 0.17]]
      - [[0.8, 0, 0.17], [0.51, 0, 0.17], [0.51, 3, 0.17], [0.8, 3, 0.17]]
      - [[0.51, 0, 0.17], [0.51, 3, 0.17], [0.51, 3, 0.34], [0.51, 0, 0.34]]
      - [[0.51, 0, 0.34], [0.22, 0, 0.34], [0.22, 3, 0.34], [0.51, 3, 0.34]]
      - [[0.22, 0, 0.34], [0.22, 3, 0.34], [0.22, 3, 0.51], [0.22, 0, 0.51]]
      - [[0.22, 0, 0.51], [-0.07, 0, 0.51], [-0.07, 3, 0.51], [0.22, 3, 0.51]]
      - [[-0.07, 0, 0.51], [-0.07, 3, 0.51], [-0.07, 3, 0.68], [-0.07, 0, 0.68]]
      - [[-0.07, 0, 0.68], [-0.36, 0, 0.68], [-0.36, 3, 0.68], [-0.07, 3, 0.68]]
      - [[-0.36, 0, 0.68], [-0.36, 3, 0.68], [-0.36, 3, 0.85], [-0.36, 0, 0.85]]
      - [[-0.36, 0, 0.85], [-0.65, 0, 0.85], [-0.65, 3, 0.85], [-0.36, 3, 0.85]]
      - [[-0.65, 0, 0.85], [-0.65, 3, 0.85], [-0.65, 3, 1.02], [-0.65, 0, 1.02]]
      - [[-0.65, 0, 1.02], [-0.94, 0, 1.02], [-0.94, 3, 1.02], [-0.65, 3, 1.02]]
      - [[-0.94, 0, 1.02], [-0.94, 3, 1.02], [-0.94, 3, 1.19], [-0.94, 0, 1.19]]
      - [[-0.94, 0, 1.19], [-1.23, 0, 1.19], [-1.23, 3, 1.19], [-0.94, 3, 1.19]]
      - [[-1.23, 0, 1.19], [-1.23, 3, 1.19], [-1.23, 3, 1.36], [-1.23, 0, 1.36]]
      - [[-1.23, 0, 1.36], [-1.52, 0, 1.36], [-1.52, 3, 1.36], [-1.23, 3, 1.36]]
      - [[-1.52, 0, 1.36], [-1.52, 3, 1.36], [-1.52, 3, 1.53], [-1.52, 0, 1.53]]
      - [[-1.52, 0, 1.53], [-1.81, 0, 1.53], [-1.81, 3, 1.53], [-1.52, 3, 1.53]]
      - [[-1.81, 0, 1.53], [-1.81, 3, 1.53], [-1.81, 3, 1.7], [-1.81, 0, 1.7]]
      - [[-1.81, 0, 1.7], [-2.1, 0, 1.7], [-2.1, 3, 1.7], [-1.81, 3, 1.7]]
      - [[-2.1, 0, 1.7], [-3, 0, 1.7], [-3, 3, 1.7], [-2.1, 3, 1.7]]
  # The facade at x = 4: wall beside and above the doors.
  - id: facade-south
    material: wall
    corners: [[4, 0, 0], [4, 0.62, 0], [4, 0.62, 3.4], [4, 0, 3.4]]
  - id: facade-north
    material: wall
    corners: [[4, 2.38, 0], [4, 3, 0], [4, 3, 3.4], [4, 2.38, 3.4]]
  - id: facade-transom
    material: wall
    corners: [[4, 0.62, 1.98], [4, 2.38, 1.98], [4, 2.38, 3.4], [4, 0.62, 3.4]]
  # The two glass doors, 88 cm wide, 198 cm high.
  - id: glass-door-1
    material: glass
    corners: [[4, 0.62, 0], [4, 1.5, 0], [4, 1.5, 1.98], [4, 0.62, 1.98]]
  - id: glass-door-2
    material: glass
    corners: [[4, 1.5, 0], [4, 2.38, 0], [4, 2.38, 1.98], [4, 1.5, 1.98]]
  # Behind the glass: a cabinet in the corridor.
  - id: cabinet
    material: wood
    box: {min: [6.5, 1.0, 0], max: [7.2, 2.0, 1.2], faces: [ceiling, x_min, x_max, y_min, y_max]}

trajectory:
  # [t, x, y, yaw_deg]: 1.7 m from the doors, facing them; then 0.6 m closer.
  poses:
    - [0, 2.3, 1.5, 0]
    - [3, 2.3, 1.5, 0]
    - [9, 2.9, 1.5, 0]
    - [13, 2.9, 1.5, 0]
