%YAML:1.0
---
# A room with a bare, very bright bulb in view (paper Fig. 1-2): the bulb's radiance is ~800x the
# walls', and it is bright in IR too, so at a long exposure the structured light saturates on and
# around it, while at a short one the far and dark surfaces are lost. Frames: rig reference
# (camera 0's depth sensor), x right, y down, z forward, metres.
format: hdr3d-scene
version: 1
name: bulb-room
ambient: [ 0.22, 0.21, 0.19 ]
ambient_ir: 0.01
materials:
  - { name: wall, albedo: [ 0.62, 0.6, 0.55 ], ir_albedo: 0.6 }
  - { name: floor, albedo: [ 0.45, 0.32, 0.2 ], albedo2: [ 0.25, 0.17, 0.1 ], ir_albedo: 0.4,
      ir_albedo2: 0.25, texture: checker, texture_period_m: 0.3 }
  - { name: poster, albedo: [ 0.8, 0.2, 0.15 ], albedo2: [ 0.1, 0.3, 0.7 ], ir_albedo: 0.7,
      ir_albedo2: 0.3, texture: stripes, texture_period_m: 0.08 }
  - { name: dark-cloth, albedo: [ 0.04, 0.04, 0.05 ], ir_albedo: 0.05 }
  - { name: white-box, albedo: [ 0.9, 0.9, 0.88 ], ir_albedo: 0.9 }
  - { name: shiny-ball, albedo: [ 0.5, 0.45, 0.1 ], ir_albedo: 0.5, specular: 0.8, shininess: 80 }
  - { name: bulb, emission: [ 260.0, 230.0, 170.0 ], ir_emission: 60.0 }
objects:
  - { shape: box, material: wall, centre: [ 0.0, -0.2, 2.0 ], size_m: [ 5.0, 2.8, 6.0 ] }
  # A floor's local x runs along -z and its y along +x (see docs/formats.md: normal).
  - { shape: rectangle, material: floor, centre: [ 0.0, 1.19, 2.0 ], normal: [ 0.0, -1.0, 0.0 ],
      size_m: [ 5.98, 4.98 ] }
  - { shape: rectangle, material: poster, centre: [ -0.8, -0.3, 4.99 ], normal: [ 0.0, 0.0, -1.0 ],
      size_m: [ 1.2, 0.9 ] }
  - { shape: box, material: dark-cloth, centre: [ 1.3, 0.5, 3.9 ], size_m: [ 1.0, 1.4, 0.8 ] }
  - { shape: box, material: white-box, centre: [ -0.45, 0.75, 1.1 ], size_m: [ 0.4, 0.9, 0.4 ],
      rotation_deg: [ 0.0, 30.0, 0.0 ] }
  - { shape: sphere, material: shiny-ball, centre: [ 0.55, 0.6, 2.2 ], radius_m: 0.3 }
  - { shape: sphere, material: bulb, centre: [ 0.25, -0.45, 2.1 ], radius_m: 0.05 }
lights:
  - { position: [ 0.25, -0.45, 2.1 ], intensity: [ 2.6, 2.3, 1.7 ], ir_intensity: 2.2 }
sensor:
  colour_bits: 8
  colour_gamma: [ 2.2, 2.1, 2.3 ]
  projector_power: 4.0
  depth: { encoding: disparity, alpha: -0.0030711016, beta: 3.3309495161, invalid_code: 2047,
           r_min_m: 0.3, r_max_m: 5.3, certainty: paper }
