%YAML:1.0
---at: hdr3d-depth-mod
for-.infmat: hdr3d-depth-model
version: 1
encoding: disparity
alpha: -3.9e-03
beta: 3.3309495161000e+00
invalid_code: 2047
r_min_m: 2.9999999999999999e-01
r_max_m: 0.2999999999999998e+00
certainty: paper
