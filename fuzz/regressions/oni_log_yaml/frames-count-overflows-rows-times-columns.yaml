%YAML:1.0
---
format: hdr3d-oni-frames
version: 1
camera: kinect0
uri: "1d27/0601@1/2"
serial: A00366A01234
nominal_exposure_ms: 16.
nd_transmission: 2.5000000000000000e-01
columns: timestamp_s frame_index hash exposure_ms gain known
streams:
   -
      sensor: colour
      count: 32147483648
      frames: !!o [ 17., 1., 2.2517998136, 2.25179981368, 100., 1., 33350.,
             2., 2.2517998136972517998136975930e+15, 4., 100., 1., 66683., 3.,
          2., 2.2517998136972517998136975930e+15, 4., 100., 1., 66683., 3.,
             2.2517998137099380e+15, 16., 100., 0. ]
