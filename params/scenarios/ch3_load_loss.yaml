# THESIS.md §3.5: sudden loss of the load on the 25 kV feeder (MATLAB study). The thesis gives
# no instant; 7 s as the sag case.
name: ch3_load_loss
description: loss of the 25 kV feeder load at 7 s (MATLAB study)
system: windfarm_25kv
duration_s: 10.0
disturbance_s: [7.0, 7.0]
controllers:
  pi: params/controllers/ch3_rt_pi.yaml
  t1: params/controllers/ch3_matlab_t1flc.yaml
  it2: params/controllers/ch3_matlab_it2flc.yaml
events:
  - {at_s: 7.0, breaker: load_breaker, closed: false}
