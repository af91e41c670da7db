# THESIS.md chapter 5: intentional islanding of the IEEE 34-bus microgrid - the utility breaker
# opens at 6 s. Before, the PV and the DFIG give 1 MW each, the grid 0.5 MW and the battery floats;
# after, the battery forms the island's voltage and frequency by its droops and takes the grid's
# share. Thesis: the battery's power settles after 17 s (PI) and within 6 s (type-2); the PV bus
# (832) peaks at 1.5 pu (PI) and 1.1 pu (type-2). The battery keeps its PI on both runs (the
# thesis gives no battery controller).
name: ch5_islanding
description: intentional islanding at 6 s, the battery forming the island (IEEE 34-bus microgrid)
system: ieee34_microgrid
duration_s: 30.0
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
  - {at_s: 6.0, breaker: utility, closed: false}
