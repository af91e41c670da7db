# THESIS.md §3.7: single-line-to-ground fault at the DFIG terminals (phase a). The thesis gives
# no duration; 0.08 s as the three-phase case.
name: ch3_slg_fault
description: single-line-to-ground fault (phase a) at the DFIG terminals for 0.08 s
system: smib
duration_s: 3.0
disturbance_s: [1.0, 1.08]
events:
  - {at_s: 1.0, fault: fault_slg, on: true}
  - {at_s: 1.08, fault: fault_slg, on: false}
