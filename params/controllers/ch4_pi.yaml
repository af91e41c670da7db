# Chapter 4: PI controller of the rotor-side current loops. The thesis gives no chapter-4 PI gains;
# Table 3.3's (P 1.387, integral time constant 0.02808 s).
dfig_rsc_controller:
  ros__parameters:
    controller_type: pi
    kp: 1.387
    ti_s: 0.02808
    output_min_pu: -1.0
    output_max_pu: 1.0
