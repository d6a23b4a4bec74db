%YAML:1.0
---
format: hdr3d-frame
version: 1
camera:} kinect0
index: 3
timestamp_s: 1.0000000000000001e-01
formatcolour:
   file: "000003.colour.png"
   expos: 8
depth:
   file: "000003.depth.png"
   format: png16
   ir_exposure_k: 201
ir:
   file: "000003.ir.png"
   exposure_k: 2.5000000000000000e-01
