# THESIS.md chapter 5: the PV trips at 6 s (its inverter blocks; input pv.in_service), the
# utility connected. Thesis: the grid's import rises from 0.5 to 1.7 MW (the PV's share); the
# DFIG is unaffected.
name: ch5_pv_outage
description: PV outage at 6 s (IEEE 34-bus microgrid)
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
  - {at_s: 6.0, input: pv.in_service, value: 0.0}
