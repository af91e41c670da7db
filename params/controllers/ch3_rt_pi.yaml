# Chapter 3 real-time study: PI controller of the rotor-side current loops (THESIS.md Table 3.3: P 1.387, I 0.02808).
# The thesis's I is read as the integral time constant of RSCAD's PI block, so ki = kp / ti_s = 49.4 /s;
# this matches the FLCs' effective integral gain Ku * Ke (type-1 39.6 /s, type-2 45.9 /s).
dfig_rsc_controller:
  ros__parameters:
    controller_type: pi
    kp: 1.387
    ti_s: 0.02808
    output_min_pu: -1.0
    output_max_pu: 1.0
