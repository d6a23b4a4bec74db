%YAML:1.0
---
format: hdr3d-rig
version: 1
reference: kinect0
cameras:
   -
      name: kinect0
      colour:
         width: 640
         height: 480
         camera_matrix: !!opencv-matrix
            rows: 3
            cols: 3
            dt: d
            data: [ 5.2510000000000002e+02, 0., 3.1960000000000002e+02,
                0., 5.2470000000000005e+02, 2.3919999999999999e+02, 0.,
                0., 1. ]
         distortion_coefficients: !!opencv-matrix
            rows: 1
            cols: 5
            dt: d
            data: [ 3.3099999999999997e-02, -1.2370000000000000e-01,
                1.1000000000000001e-03, -6.9999999999999999e-04,
                9.1200000000000003e-02 ]
      depth:
         width: 640
         height: 480
         camera_matrix: !!opencv-matrix
            rows: 3
            cols: 3
            dt: d
            data: [ 5.8529999999999995e+02, 0., 3.1410000000000002e+02,
                0., 5.8589999999999998e+02, 2.4280000000000001e+02, 0.,
                0., 1. ]
         distortion_coefficients: !!opencv-matrix
            rows: 1
            cols: 5
            dt: d
            data: [ -7.0999999999999994e-02, 1.9230000000000000e-01,
                -1.1999999999999999e-03, 2.9999999999999997e-04, 0. ]
      colour_from_depth:
         rotation: !!opencv-matrix
            rows: 3
            cols: 3
            dt: d
            data: [ 9.9999230477216505e-01, -3.8883518072810764e-04,
                3.9037422629508885e-03, 3.9188279571222883e-04,
                9.9999961904812695e-01, -7.7995607269430614e-04,
                -3.9034375014524759e-03, 7.8147988018636679e-04,
                9.9999207620104125e-01 ]
         translation_m: !!opencv-matrix
            rows: 3
            cols: 1
            dt: d
            data: [ -2.5399999999999999e-02, 2.9999999999999997e-04,
                1.1000000000000001e-03 ]
      ref_from_depth:
         rotation: !!opencv-matrix
            rows: 3
            cols: 3
            dt: d
            data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
         translation_m: !!opencv-matrix
            rows: 3
            cols: 1
            dt: d
            data: [ 0., 0., 0. ]
   -
      name: kinect1
      colour:
         width: 640
         height: 480
         camera_matrix: !!opencv-matrix
            rows: 3
            cols: 3
            dt: d
            data: [ 5.2610000000000002e+02, 0., 3.1960000000000002e+02,
                0., 5.2570000000000005e+02, 2.3919999999999999e+02, 0.,
                0., 1. ]
         distortion_coefficients: !!opencv-matrix
            rows: 1
            cols: 5
            dt: d
            data: [ 3.3099999999999997e-02, -1.2370000000000000e-01,
                1.1000000000000001e-03, -6.9999999999999999e-04,
                9.1200000000000003e-02 ]
      depth:
         width: 640
         height: 480
         camera_matrix: !!opencv-matrix
            rows: 3
            cols: 3
            dt: d
            data: [ 5.8529999999999995e+02, 0., 3.1410000000000002e+02,
                0., 5.8489999999999998e+02, 2.4280000000000001e+02, 0.,
                0., 1. ]
         distortion_coefficients: !!opencv-matrix
            rows: 1
            cols: 5
            dt: d
            data: [ -7.0999999999999994e-02, 1.9230000000000000e-01,
                -1.1999999999999999e-03, 2.9999999999999997e-04, 0. ]
      colour_from_depth:
         rotation: !!opencv-matrix
            rows: 3
            cols: 3
            dt: d
            data: [ 9.9999230477216505e-01, -3.8883518072810764e-04,
                3.9037422629508885e-03, 3.9188279571222883e-04,
                9.9999961904812695e-01, -7.7995607269430614e-04,
                -3.9034375014524759e-03, 7.8147988018636679e-04,
                9.9999207620104125e-01 ]
         translation_m: !!opencv-matrix
            rows: 3
            cols: 1
            dt: d
            data: [ -2.5399999999999999e-02, 2.9999999999999997e-04,
                1.1000000000000001e-03 ]
      ref_from_depth:
         rotation: !!opencv-matrix
            rows: 3
            cols: 3
            dt: d
            data: [ -1., -1.2245855673176636e-16, 1.2246263884694210e-18,
                1.2246467991473532e-16, -9.9995000041666526e-01,
                9.9998333341666645e-03, 0., 9.9998333341666645e-03,
                9.9995000041666526e-01 ]
         translation_m: !!opencv-matrix
            rows: 3
            cols: 1
            dt: d
            data: [ 1.1999999999999999e-03, 6.0100000000000001e-02,
                -5.0000000000000001e-04 ]
: 10
