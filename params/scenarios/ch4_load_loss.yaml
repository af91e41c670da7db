# THESIS.md chapter 4: loss of the 450 kW + 225 kvar load at bus 890 at t = 10 s. Thesis: the
# export at bus 800 changes to 0.63 MW and 0.1 Mvar; bus 890 at about 0.9 pu.
name: ch4_load_loss
description: loss of the 890 load (450 kW, 225 kvar) at 10 s (IEEE 34-bus feeder)
system: ieee34_dfig
duration_s: 30.0
disturbance_s: [10.0, 10.0]
controllers:
  pi: params/controllers/ch4_pi.yaml
  t1: params/controllers/ch4_t1flc.yaml
  it2: params/controllers/ch4_it2flc.yaml
events:
  - {at_s: 10.0, breaker: load.s890, closed: false}
