%YAML:1.0
---
format: hdr3d-virtual-camera
version: 1
name: point-of-eye
camera:
   width: 800
   height: 600
   camera_matrix: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ .nan, 0., 3.9950000000000000e+02, 0., 600.,
          2.9950000000000000e+02, 0., 0., 1. ]
   distortion_coefficients: !!opencv-matrix
      rows: 1
      cols: 5
      dt: d
      data: [ 0., 0., 0., 0., 0. ]
ref_from_camera:
   rotation: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 9.9875026039496628e-01, 0., 4.9979169270678331e-02, 0., 1.,
          0., -4.9979169270678331e-02, 0., 9.9875026039496628e-01 ]
   translation_m: !!opencv-matrix
      rows: 3
      cols: 1
      dt: d
      data: [ 2.9999999999999999e-02, -8.0000000000000002e-02,
          -2.0000000000000000e-02 ]
