%YAML:1.0
---
# A glare scene: a bright room in strong light, seen by a camera whose response is not a gamma
# curve (Mann's comparametric sigmoid, a different shape per channel). At the nominal exposure
# (k = 1) most of the walls sit near or beyond clipping: a lamp close to the back wall, a
# sunlit window, a shiny ball with highlights, white surfaces; only a dark sofa and the shadows
# are well exposed. A merge must recover the bright half from the short exposures without
# letting the nearly clipped long-exposure samples pull it down. Frames: rig reference, metres.
format: hdr3d-scene
version: 1
name: glare
ambient: [ 0.85, 0.8, 0.75 ]
ambient_ir: 0.01
materials:
  - { name: wall, albedo: [ 0.8, 0.78, 0.72 ], ir_albedo: 0.7 }
  - { name: floor, albedo: [ 0.6, 0.5, 0.35 ], albedo2: [ 0.3, 0.25, 0.18 ], ir_albedo: 0.5,
      ir_albedo2: 0.3, texture: checker, texture_period_m: 0.25 }
  - { name: poster, albedo: [ 0.85, 0.3, 0.2 ], albedo2: [ 0.15, 0.35, 0.8 ], ir_albedo: 0.6,
      ir_albedo2: 0.3, texture: stripes, texture_period_m: 0.07 }
  - { name: sofa, albedo: [ 0.05, 0.06, 0.09 ], ir_albedo: 0.1 }
  - { name: white-box, albedo: [ 0.92, 0.92, 0.9 ], ir_albedo: 0.9 }
  - { name: shiny-ball, albedo: [ 0.6, 0.55, 0.2 ], ir_albedo: 0.5, specular: 0.9, shininess: 50 }
  - { name: window, emission: [ 7.0, 7.5, 8.5 ], ir_emission: 3.0 }
objects:
  - { shape: box, material: wall, centre: [ 0.0, -0.2, 2.0 ], size_m: [ 5.0, 2.8, 6.0 ] }
  - { shape: rectangle, material: floor, centre: [ 0.0, 1.19, 2.0 ], normal: [ 0.0, -1.0, 0.0 ],
      size_m: [ 5.98, 4.98 ] }
  - { shape: rectangle, material: poster, centre: [ -0.9, -0.3, 4.99 ], normal: [ 0.0, 0.0, -1.0 ],
      size_m: [ 1.2, 0.9 ] }
  - { shape: rectangle, material: window, centre: [ 0.9, -0.4, 4.99 ], normal: [ 0.0, 0.0, -1.0 ],
      size_m: [ 1.0, 0.8 ] }
  - { shape: box, material: sofa, centre: [ 1.2, 0.6, 3.6 ], size_m: [ 1.4, 1.2, 0.8 ] }
  - { shape: box, material: white-box, centre: [ -0.5, 0.75, 1.3 ], size_m: [ 0.4, 0.9, 0.4 ],
      rotation_deg: [ 0.0, 30.0, 0.0 ] }
  - { shape: sphere, material: shiny-ball, centre: [ 0.45, 0.6, 2.1 ], radius_m: 0.3 }
lights:
  - { position: [ -0.3, -0.9, 3.6 ], intensity: [ 6.0, 5.6, 4.8 ], ir_intensity: 1.0 }
  - { position: [ 0.9, -0.4, 4.6 ], intensity: [ 3.0, 3.2, 3.6 ], ir_intensity: 1.0 }
sensor:
  colour_bits: 8
  colour_response: { model: sigmoid, a: [ 0.95, 0.9, 0.85 ], b: [ 1.2, 1.0, 0.8 ],
                     c: [ 0.48, 0.5, 0.55 ] }
  projector_power: 4.0
  depth: { encoding: disparity, alpha: -0.0030711016, beta: 3.3309495161, invalid_code: 2047,
           r_min_m: 0.3, r_max_m: 5.3, certainty: paper }
