%YAML:1.0
---
# A room with a sunlit window: the window pane is ~200x brighter than the walls and sunlight
# falls through it onto the floor and a table. Sunlight carries strong IR, so at a long exposure
# the structured-light pattern is washed out on the sunlit patch and the window; at a short one
# the shaded far corner is too dark. Frames: rig reference, x right, y down, z forward, metres.
format: hdr3d-scene
version: 1
name: sunlit-window
ambient: [ 0.18, 0.19, 0.22 ]
ambient_ir: 0.01
materials:
  - { name: wall, albedo: [ 0.7, 0.68, 0.62 ], ir_albedo: 0.65 }
  - { name: floor, albedo: [ 0.5, 0.4, 0.3 ], albedo2: [ 0.35, 0.27, 0.2 ], ir_albedo: 0.45,
      ir_albedo2: 0.3, texture: stripes, texture_period_m: 0.15 }
  - { name: table, albedo: [ 0.55, 0.35, 0.2 ], ir_albedo: 0.5, specular: 0.3, shininess: 40 }
  - { name: sofa, albedo: [ 0.12, 0.14, 0.3 ], ir_albedo: 0.15 }
  - { name: window, emission: [ 55.0, 60.0, 70.0 ], ir_emission: 25.0 }
objects:
  - { shape: box, material: wall, centre: [ 0.0, -0.1, 2.0 ], size_m: [ 5.0, 2.6, 5.0 ] }
  - { shape: rectangle, material: floor, centre: [ 0.0, 1.19, 2.0 ], normal: [ 0.0, -1.0, 0.0 ],
      size_m: [ 4.98, 4.98 ] }
  - { shape: rectangle, material: window, centre: [ -0.8, -0.25, 4.49 ], normal: [ 0.0, 0.0, -1.0 ],
      size_m: [ 1.4, 1.1 ] }
  - { shape: box, material: table, centre: [ -0.7, 0.8, 3.3 ], size_m: [ 1.0, 0.8, 0.7 ] }
  - { shape: box, material: sofa, centre: [ 1.2, 0.75, 3.7 ], size_m: [ 1.6, 0.9, 0.9 ] }
lights:
  # Sunlight entering through the window: bright and rich in IR, falling on the table and floor.
  - { position: [ -0.8, -0.5, 3.7 ], intensity: [ 14.0, 13.5, 12.0 ], ir_intensity: 12.0 }
sensor:
  colour_bits: 8
  colour_gamma: [ 2.2, 2.2, 2.2 ]
  projector_power: 4.0
  depth: { encoding: disparity, alpha: -0.0030711016, beta: 3.3309495161, invalid_code: 2047,
           r_min_m: 0.3, r_max_m: 5.3, certainty: paper }
