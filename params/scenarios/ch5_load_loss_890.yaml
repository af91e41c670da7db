# THESIS.md chapter 5: loss of the 450 kW + 225 kvar load at bus 890 at 6 s, the utility
# connected. Thesis: the grid's power falls to 0.2 MW; it settles in 1.5 s (PI) and 0.5 s
# (type-2); bus 890 rises to 1.15 pu (PI; 832 and 848 to 1.08 pu) and 1.05 pu (type-2).
name: ch5_load_loss_890
description: loss of the 890 load (450 kW, 225 kvar) at 6 s (IEEE 34-bus microgrid)
system: ieee34_microgrid
duration_s: 12.0
disturbance_s: [6.0, 6.0]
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
  - {at_s: 6.0, breaker: load.s890, closed: false}
