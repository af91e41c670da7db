# THESIS.md chapter 4: wind 12 -> 10 m/s at t = 10 s (the thesis gives no instant; as the
# fault). Thesis: P falls to 0.95 MW; type-1 reaches the new steady state in 20 s, type-2 in
# 15 s; bus 800 powers settle within 10 s.
name: ch4_wind_step
description: wind 12 -> 10 m/s at 10 s (IEEE 34-bus feeder)
system: ieee34_dfig
duration_s: 40.0
disturbance_s: [10.0, 10.0]
controllers:
  pi: params/controllers/ch4_pi.yaml
  t1: params/controllers/ch4_t1flc.yaml
  it2: params/controllers/ch4_it2flc.yaml
events:
  - {at_s: 10.0, wind_m_s: 10.0}
