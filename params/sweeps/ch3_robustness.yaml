# The thesis's robustness claim (THESIS.md §3, §6): PI, type-1 and type-2 on the chapter-3
# fault with the machine's resistances and inductances and the inertia +-20 % off the values
# the controllers were designed for, the grid's strength and the wind varied; ISE over the
# 0.6 s after the fault (as params/tune/ch3_it2_fault.yaml). Then the type-2 FLC at FOU
# half-widths from 0 (type-1 sets) upward on the nominal plant: the thesis's conclusion is
# that the FOU should be neither too narrow nor too wide.
scenario: ch3_three_phase_fault
window_s: [1.15, 1.75]
controllers: [pi, t1, it2]
samples: {monte_carlo: 40, seed: 1}
perturb:
  - {name: machine.rs_pu, scale: [0.8, 1.2]}
  - {name: machine.rr_pu, scale: [0.8, 1.2]}
  - {name: machine.lls_pu, scale: [0.8, 1.2]}
  - {name: machine.llr_pu, scale: [0.8, 1.2]}
  - {name: machine.lm_pu, scale: [0.8, 1.2]}
  - {name: drive_train.h_generator_s, scale: [0.8, 1.2]}
  - {name: grid.short_circuit_ratio, values: [10.0, 20.0, 40.0]}
  - {name: wind_m_s, scale: [0.9, 1.0]}
fou_widths: [0.0, 0.01, 0.02, 0.04, 0.06, 0.08, 0.12, 0.16, 0.24]
