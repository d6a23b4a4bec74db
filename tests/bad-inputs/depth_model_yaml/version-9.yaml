%YAML:1.0
---
format: hdr3d-depth-model
version: 9
encoding: disparity
alpha: -3.0711015999999999e-03
beta: 3.3309495161000000e+00
invalid_code: 2047
r_min_m: 2.9999999999999999e-01
r_max_m: 5.2999999999999998e+00
certainty: paper
