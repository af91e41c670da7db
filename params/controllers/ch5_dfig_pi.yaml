# Chapter 5 microgrid: PI controller of the DFIG rotor-side power loops (THESIS.md Table 5.1: P 1.4387, I 0.3898;
# I read as the integral time constant, as in chapter 3).
dfig_rsc_controller:
  ros__parameters:
    controller_type: pi
    kp: 1.4387
    ti_s: 0.3898
    output_min_pu: -1.0
    output_max_pu: 1.0
