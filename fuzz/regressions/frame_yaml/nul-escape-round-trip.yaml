%YAML:1.0
format: hdr3d-frame
version: 1
camera: knect0
index: 3
timestamp_s: 8
depth:
   file: "\00003png"
   format: png16
   ir_exposure_k: 201
ir:
   file: "003.ng"
   exposure_k: 2
