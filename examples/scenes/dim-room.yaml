%YAML:1.0
---
# A dim room: no lamp in view and little light, so that even the longest exposure (k = 1)
# never rises above about half the code range and the short ones sink into read noise. A
# response fitted to it is narrow (the bright codes and the full-well scale are extrapolated,
# which hdr3d-estimate-response reports), and an exposure ratio measured from a dark pair must
# not be pulled by the noise-lifted dark samples. Frames: rig reference, metres.
format: hdr3d-scene
version: 1
name: dim-room
ambient: [ 0.16, 0.15, 0.14 ]
ambient_ir: 0.01
materials:
  - { name: wall, albedo: [ 0.6, 0.58, 0.55 ], ir_albedo: 0.6 }
  - { name: floor, albedo: [ 0.45, 0.35, 0.25 ], albedo2: [ 0.2, 0.15, 0.1 ], ir_albedo: 0.4,
      ir_albedo2: 0.2, texture: checker, texture_period_m: 0.3 }
  - { name: poster, albedo: [ 0.7, 0.25, 0.2 ], albedo2: [ 0.1, 0.3, 0.6 ], ir_albedo: 0.6,
      ir_albedo2: 0.3, texture: stripes, texture_period_m: 0.1 }
  - { name: cloth, albedo: [ 0.05, 0.05, 0.06 ], ir_albedo: 0.05 }
  - { name: box, albedo: [ 0.85, 0.85, 0.82 ], ir_albedo: 0.85 }
objects:
  - { shape: box, material: wall, centre: [ 0.0, -0.2, 2.0 ], size_m: [ 5.0, 2.8, 6.0 ] }
  - { shape: rectangle, material: floor, centre: [ 0.0, 1.19, 2.0 ], normal: [ 0.0, -1.0, 0.0 ],
      size_m: [ 5.98, 4.98 ] }
  - { shape: rectangle, material: poster, centre: [ -0.8, -0.3, 4.99 ], normal: [ 0.0, 0.0, -1.0 ],
      size_m: [ 1.2, 0.9 ] }
  - { shape: box, material: cloth, centre: [ 1.3, 0.5, 3.9 ], size_m: [ 1.0, 1.4, 0.8 ] }
  - { shape: box, material: box, centre: [ -0.45, 0.75, 1.6 ], size_m: [ 0.4, 0.9, 0.4 ],
      rotation_deg: [ 0.0, 30.0, 0.0 ] }
lights:
  - { position: [ 0.5, -1.0, 1.5 ], intensity: [ 0.15, 0.14, 0.12 ], ir_intensity: 0.0 }
sensor:
  colour_bits: 8
  colour_gamma: [ 2.2, 2.2, 2.2 ]
  projector_power: 4.0
  depth: { encoding: disparity, alpha: -0.0030711016, beta: 3.3309495161, invalid_code: 2047,
           r_min_m: 0.3, r_max_m: 5.3, certainty: paper }
