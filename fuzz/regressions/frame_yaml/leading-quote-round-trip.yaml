%YAML:1.
format: hdr3d-frame
version: 1
camera: k0
index:3
timestamp_s: 8
depth:
   file:g"
   format: png16
   ir_exposure_k:1
ir:
   file:''''
   exposure_k:2
