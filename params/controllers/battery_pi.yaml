# The battery inverter's loop (`battery/inverter`): a PI. The thesis gives no battery gains.
# Connected it takes the power errors (a power loop of about 0.6 s); islanded the terminal
# voltage errors, the current it adds charging the filter capacitor (0.05 pu): kp 0.033 puts the
# voltage loop's crossover at about 40 Hz, a fifth of the 200 Hz current loop, and ti 0.02 s its
# integral corner a fifth below that.
battery_controller:
  ros__parameters:
    controller_type: pi
    kp: 0.033
    ti_s: 0.02
    output_min_pu: -1.1
    output_max_pu: 1.1
