# THESIS.md §3.7.4 / Table 3.4: three-phase short circuit at the DFIG terminals for 0.08 s.
# The thesis does not give the instant; 1.0 s leaves the start-up settled.
name: ch3_three_phase_fault
description: three-phase short circuit at the DFIG terminals for 0.08 s (Table 3.4)
system: smib
duration_s: 3.0
disturbance_s: [1.0, 1.08]
events:
  - {at_s: 1.0, fault: fault_3ph, on: true}
  - {at_s: 1.08, fault: fault_3ph, on: false}
