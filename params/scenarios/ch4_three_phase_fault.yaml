# THESIS.md chapter 4: three-phase fault at bus 890 at t = 10 s, cleared at 10.08 s, the DFIG
# at 848 (P 1.5 MW, Q 0.3 Mvar). Thesis: DC link 1.73 kV (type-1) / 1.65 kV (type-2); power
# oscillations > 23 s (type-1) / 17 s (type-2); bus 800 stays at 1.05 pu, 890 at 0.91 pu.
name: ch4_three_phase_fault
description: three-phase fault at bus 890, 10 s to 10.08 s (IEEE 34-bus feeder)
system: ieee34_dfig
duration_s: 40.0
disturbance_s: [10.0, 10.08]
controllers:
  pi: params/controllers/ch4_pi.yaml
  t1: params/controllers/ch4_t1flc.yaml
  it2: params/controllers/ch4_it2flc.yaml
events:
  - {at_s: 10.0, fault: fault_3ph, on: true}
  - {at_s: 10.08, fault: fault_3ph, on: false}
