%YAML:1.0
---
format: hdr3d-depth-model
version: 1
encoding: metric
units_per_metre: 5000.
invalid_code: 0
r_min_m: 2.9999999999999999e-01
r_max_m: 10.
certainty: inverse_variance
sigma_at_1m_m: 1.5000000000000000e-03
