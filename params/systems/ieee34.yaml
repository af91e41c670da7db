# System `ieee34`: the IEEE 34-node test feeder alone (THESIS.md chapter 4, without the DFIG),
# read at run time from its OpenDSS model in data/ieee34/opendss_34bus (BSD-3, see the README
# there): the Mod2 arrangement (each distributed load at a mid-segment bus), the published
# regulator taps (12/5/5, 13/11/12) as the starting taps. Every line's coupled 3x3 (or 1x1)
# impedance and shunt capacitance, the 69 kV source at 1.05 pu behind the stiff 69/24.9 kV
# delta-wye substation transformer, XFM-1, the six single-phase regulators with their controls,
# the capacitors at 844 and 848, and every load with its connection and model (OpenDSS's
# voltage limits included). These are the ROS 2 parameters of the /plant node.
# Where the data are silent (OpenDSS defaults, kept): tap delay after the first tap 2 s, tap
# step 0.00625 pu, +-16 taps.
plant:
  ros__parameters:
    system: ieee34
    step_s: 50.0e-6
    # One row of bus voltages (fundamental over the last cycle) every 10 ms.
    record_period_s: 0.01
    frequency_hz: 60.0
    feeder:
      script: data/ieee34/opendss_34bus/Run_IEEE34Mod2.dss
      # false: the regulators' controls move the taps; true: the taps stay where they are.
      hold_taps: false
      tap_delay_s: 2.0
      tap_step_pu: 0.00625
      max_tap: 16
    # Where the system's faults (fault_3ph, fault_slg) are.
    fault_bus: "890"
    fault_r_ohm: 0.001
