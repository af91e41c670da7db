# Chapter 5 microgrid: PI controller of the PV inverter power loops (THESIS.md Table 5.1: P 0.055, I 0.52525;
# I read as the integral time constant, as in chapter 3).
pv_controller:
  ros__parameters:
    controller_type: pi
    kp: 0.055
    ti_s: 0.52525
    output_min_pu: -1.0
    output_max_pu: 1.0
