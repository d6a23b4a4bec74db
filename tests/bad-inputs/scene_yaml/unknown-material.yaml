%YAML:1.0
---
# A response-calibration chart: a matte wall lit by a lamp close to it, so that radiance falls
# off smoothly over ~200:1 across the image and every code is seen, through many pixels, at
# several exposures. Robertson's and Debevec's methods need such overlap: a scene of a few flat
# plateaus (like bulb-room) links too few codes. Frames: rig reference, metres.
format: hdr3d-scene
version: 1
name: wyckoff-chart
ambient: [ 0.01, 0.01, 0.01 ]
ambient_ir: 0.01
materials:
  - { name: matte-wall, albedo: [ 0.8, 0.8, 0.8 ], ir_albedo: 0.8 }
objects:
  - { shape: plane, material: nosuch, centre: [ 0.0, 0.0, 2.0 ], normal: [ 0.0, 0.0, -1.0 ] }
lights:
  - { position: [ 0.2, 0.1, 1.8 ], intensity: [ 0.5, 0.5, 0.5 ], ir_intensity: 0.0 }
sensor:
  colour_bits: 8
  colour_gamma: [ 2.2, 2.1, 2.3 ]
  depth: { encoding: disparity, alpha: -0.0030711016, beta: 3.3309495161, invalid_code: 2047,
           r_min_m: 0.3, r_max_m: 5.3, certainty: paper }
