# THESIS.md chapter 5: a three-phase fault on the feeder near bus 832 (the PV's bus) at 6 s,
# cleared after 5 cycles (the thesis does not say: as chapter 4's 80 ms), through the system's
# 35 ohm. Thesis: the PV bus falls to 0.43 pu (PI) and 0.5 pu (type-2) and oscillates for more
# than 5 s (PI), settled within 3 s (type-2); the DFIG bus (848) falls to 0.46 pu (PI) and
# 0.57 pu (type-2).
name: ch5_three_phase_fault_832
description: three-phase fault near bus 832, 6 s to 6.08 s (IEEE 34-bus microgrid)
system: ieee34_microgrid
duration_s: 15.0
disturbance_s: [6.0, 6.08]
controllers:
  pi:
    dfig/rsc: params/controllers/ch5_dfig_pi.yaml
    pv/inverter: params/controllers/ch5_pv_pi.yaml
    battery/inverter: params/controllers/battery_pi.yaml
  it2:
    dfig/rsc: params/controllers/ch5_dfig_it2flc.yaml
    pv/inverter: params/controllers/ch5_pv_it2flc.yaml
    battery/inverter: params/controllers/battery_pi.yaml
events:
  - {at_s: 6.0, fault: fault_3ph, on: true}
  - {at_s: 6.08, fault: fault_3ph, on: false}
