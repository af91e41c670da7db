# The PV unit alone on a stiff grid: a three-phase fault at its terminals for 0.1 s.
name: pv_smib_three_phase_fault
description: three-phase fault at the PV inverter's terminals for 0.1 s (stiff grid)
system: pv_smib
duration_s: 12.0
disturbance_s: [2.0, 2.1]
controllers:
  pi: params/controllers/ch5_pv_pi.yaml
  it2: params/controllers/ch5_pv_it2flc.yaml
events:
  - {at_s: 2.0, fault: fault_3ph, on: true}
  - {at_s: 2.1, fault: fault_3ph, on: false}
