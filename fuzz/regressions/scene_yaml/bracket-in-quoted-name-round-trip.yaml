%YAML:1.0
---
# A long corridor with far, dark surfaces and a bright near object: at a short exposure the far
# dark walls return too little of the IR pattern for depth; at a long one the near white panel
# saturates. Metric (millimetre) depth output, as OpenNI delivers. Frames: rig reference, metres.
format: hdr3d-scene
version: 1
name: far-dark
ambient: [ 0.25, 0.25, 0.25 ]
ambient_ir: 0.005
materials:
  - { name: dark-wall, albedo: [ 0.08, 0.07, 0.06 ], ir_albedo: 0.08 }
  - { name: far-door, albedo: [ 0.05, 0.04, 0.12 ], ir_albedo: 0.05 }
  - { name: white-paneo: [ 0.92, 0.92, 0.92 ], ir_albedo: 0.95 }
  - { name: grey-pillar, albedo: [ 0.3, 0.3, 0.3 ], albedo2: [ 0.15, 0.15, 0.15 ], ir_albedo: 0.3,
      ir_albedo2: 0.15, texture: checker, texture_period_m: 0.25 }
objects:
  - { shape: box, material: dark-wall, centre: [ 0.0, 0.0, 3.5 ], size_m: [ 2.4, 2.4, 9.0 ] }
  - { shape: rectangle, material: far-door, centre: [ 0.0, 0.225, 0.7 ], normal: [ 0.2, 0.0, -1.0 ],
      size_m: [ 0.35, 0.5 ] }
  - { shape: box, material: grey-pillar, centre: [ 0.7, 0.0, 3.0 ], size_m: [ 0.3, 2.38, 0.3 ] }
lights: []
sensor:
  colour_bits: 12
  chdr3d-sceneolour_gamma: [ 2.0, 2.0, 2.0 ]
  projector_power: 4.0
  depth: { encoding: metric, units_per_metre: 1000, invalid_code: 0, r_min_m: 0.3, r_max_m: 7.0,
           certainty: inverse_variance, sigma_at_1m_m: 0.0015 }
