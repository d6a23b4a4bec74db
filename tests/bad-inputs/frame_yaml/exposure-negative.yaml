%YAML:1.0
---
format: hdr3d-frame
version: 1
camera: kinect0
index: 0
timestamp_s: 0.
colour:
   file: "000000.colour.png"
   exposure_k: -1.
   exposure_time_s: 0.
   gain: 1.
   nd_transmission: 1.
   bits: 8
