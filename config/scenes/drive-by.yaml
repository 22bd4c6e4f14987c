# Drive-by experiment (thesis section 7.2, fig. 7.5-7.7), all nine combinations in one pass.
# The thesis moved the scanner on a track between two aisles of white paper past one sample at a
# time (glass, mirror, aluminium; transparent plastic is not modelled) with a second white aisle
# d_bg = 0.5, 1.1 or 1.6 m behind the sample. One scene cannot change d_bg during a run, so this
# scene places nine stations 3 m apart along one straight track, in this order:
#   glass 0.5, glass 1.1, glass 1.6, mirror 0.5, mirror 1.1, mirror 1.6,
#   aluminium 0.5, aluminium 1.1, aluminium 1.6   (station centres x = 1.5, 4.5, ..., 25.5)
# Each sample is 52 cm wide (thesis 7.1), set into the sample aisle 1.0 m left of the track
# (y = 1.0); its background strip (2.8 m wide) lies at y = 1.0 + d_bg; the opposite aisle at
# y = -1.0 is what the mirror and the aluminium show. The scanner (yaw 0) passes at a constant
# 0.2 m/s instead of the thesis' 0.0036 m/s, so every sample is seen from -135 to +135 degrees
# including perpendicular incidence (Pos. B). The distance to the aisle is our choice: the thesis
# does not state it. Truth labels tell which station an echo came from (object ids).
version: 1
seed: 20170201
noise: on

scanner:
  height: 0.30

materials:
  paper:     {kind: diffuse, albedo: 1.0, exponent: 0.5}   # white paper: the reference
  glass:     {kind: glass}
  mirror:    {kind: mirror}
  aluminium: {kind: metal}

objects:
  - {id: aisle-opposite, material: paper, points: [[-2.5, -1.0], [29.0, -1.0]]}
  - {id: track-start, material: paper, points: [[-2.5, -1.0], [-2.5, 1.0]]}
  - {id: track-end, material: paper, points: [[29.0, -1.0], [29.0, 1.0]]}
  - {id: aisle-0, material: paper, points: [[-2.5, 1.0], [1.24, 1.0]]}
  - {id: sample-0-glass-0.5, material: glass, points: [[1.24, 1.0], [1.76, 1.0]]}
  - {id: background-0-0.5, material: paper, points: [[0.1, 1.5], [2.9, 1.5]]}
  - {id: aisle-1, material: paper, points: [[1.76, 1.0], [4.24, 1.0]]}
  - {id: sample-1-glass-1.1, material: glass, points: [[4.24, 1.0], [4.76, 1.0]]}
  - {id: background-1-1.1, material: paper, points: [[3.1, 2.1], [5.9, 2.1]]}
  - {id: aisle-2, material: paper, points: [[4.76, 1.0], [7.24, 1.0]]}
  - {id: sample-2-glass-1.6, material: glass, points: [[7.24, 1.0], [7.76, 1.0]]}
  - {id: background-2-1.6, material: paper, points: [[6.1, 2.6], [8.9, 2.6]]}
  - {id: aisle-3, material: paper, points: [[7.76, 1.0], [10.24, 1.0]]}
  - {id: sample-3-mirror-0.5, material: mirror, points: [[10.24, 1.0], [10.76, 1.0]]}
  - {id: background-3-0.5, material: paper, points: [[9.1, 1.5], [11.9, 1.5]]}
  - {id: aisle-4, material: paper, points: [[10.76, 1.0], [13.24, 1.0]]}
  - {id: sample-4-mirror-1.1, material: mirror, points: [[13.24, 1.0], [13.76, 1.0]]}
  - {id: background-4-1.1, material: paper, points: [[12.1, 2.1], [14.9, 2.1]]}
  - {id: aisle-5, material: paper, points: [[13.76, 1.0], [16.24, 1.0]]}
  - {id: sample-5-mirror-1.6, material: mirror, points: [[16.24, 1.0], [16.76, 1.0]]}
  - {id: background-5-1.6, material: paper, points: [[15.1, 2.6], [17.9, 2.6]]}
  - {id: aisle-6, material: paper, points: [[16.76, 1.0], [19.24, 1.0]]}
  - {id: sample-6-aluminium-0.5, material: aluminium, points: [[19.24, 1.0], [19.76, 1.0]]}
  - {id: background-6-0.5, material: paper, points: [[18.1, 1.5], [20.9, 1.5]]}
  - {id: aisle-7, material: paper, points: [[19.76, 1.0], [22.24, 1.0]]}
  - {id: sample-7-aluminium-1.1, material: aluminium, points: [[22.24, 1.0], [22.76, 1.0]]}
  - {id: background-7-1.1, material: paper, points: [[21.1, 2.1], [23.9, 2.1]]}
  - {id: aisle-8, material: paper, points: [[22.76, 1.0], [25.24, 1.0]]}
  - {id: sample-8-aluminium-1.6, material: aluminium, points: [[25.24, 1.0], [25.76, 1.0]]}
  - {id: background-8-1.6, material: paper, points: [[24.1, 2.6], [26.9, 2.6]]}
  - {id: aisle-9, material: paper, points: [[25.76, 1.0], [29.0, 1.0]]}

# 29.5 m at 0.2 m/s: 148 s.
trajectory:
  poses:
    - [0, -1.5, 0, 0]
    - [147.5, 28.0, 0, 0]
