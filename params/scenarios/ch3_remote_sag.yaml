# THESIS.md §3.5.1: remote fault on the 120 kV system - a 0.15 pu voltage drop for 0.5 s at
# t = 7 s (MATLAB study; the thesis compares type-1 and type-2 with 3x3 rules).
name: ch3_remote_sag
description: 0.15 pu sag on the 120 kV grid for 0.5 s at 7 s (MATLAB study, Fig 3.9)
system: windfarm_25kv
duration_s: 10.0
disturbance_s: [7.0, 7.5]
controllers:
  pi: params/controllers/ch3_rt_pi.yaml
  t1: params/controllers/ch3_matlab_t1flc.yaml
  it2: params/controllers/ch3_matlab_it2flc.yaml
events:
  - {at_s: 7.0, grid_voltage_pu: 0.85}
  - {at_s: 7.5, grid_voltage_pu: 1.0}
