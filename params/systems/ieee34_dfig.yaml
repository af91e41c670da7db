# System `ieee34_dfig`: THESIS.md chapter 4 - the 1.5 MW, 0.69 kV, 60 Hz DFIG on the IEEE 34-node
# feeder at bus 848 through a 2 MVA transformer; converter 40 %, rated rotor speed 1.02 pu,
# crowbar; P reference 1.5 MW (the MPPT power at 12 m/s), Q reference 0.3 Mvar. The feeder is
# `ieee34`'s (params/systems/ieee34.yaml, data/ieee34): its 69 kV source is the grid.
# These are the ROS 2 parameters of the /plant node.
# Where the thesis is silent or inconsistent (say which):
# - the transformer: the thesis writes 4.16/0.69 kV, but bus 848 is a 24.9 kV bus (a 4.16 kV
#   winding cannot join it): 24.9/0.69 kV, both windings grounded wye (no phase shift), 6 % / 0.6 %
#   on its 2 MVA;
# - the machine rating 1.667 MVA (1.5 MW at 0.9 power factor, the MathWorks 1.5 MW machine whose
#   per-unit data it uses): P 1.5 MW = 0.9 pu, Q 0.3 Mvar = 0.18 pu;
# - rated speed 1.02 pu at 12 m/s; DC link 1.5 kV (the thesis's 1.73 kV peak is 15.4 % above
#   its steady state); the converter, crowbar and chopper as `smib`;
# - the regulators start at the taps their controls settle at with the DFIG in (settle_taps);
# - the chapter-4 faults are at bus 890 (`fault_bus`), bolted (1 mOhm).
plant:
  ros__parameters:
    system: ieee34_dfig
    step_s: 50.0e-6
    control_period_s: 100.0e-6
    command_delay_periods: 1
    record_period_s: 0.5e-3
    rating_va: 1.6667e6
    v_rms_ll_v: 690.0
    frequency_hz: 60.0
    rated_speed_pu: 1.02
    wind_m_s: 12.0
    q_ref_pu: 0.18
    turbine:
      power_at_base_wind_pu: 0.9
    dfig_bus: "848"
    transformer:
      rating_va: 2.0e6
      hv_v_rms_ll_v: 24.9e3
      x_pu: 0.06
      r_pu: 0.006
    converter:
      rating_fraction: 0.4
    # 1.5 kV: the thesis's DC link peak of 1.73 kV is 15.4 % above its steady state.
    dc_link:
      v_v: 1500.0
    feeder:
      script: data/ieee34/opendss_34bus/Run_IEEE34Mod2.dss
      hold_taps: false
      # The published taps are the feeder's without the DFIG; with 1.5 MW injected at 848 the
      # regulators settle at other taps. The run starts from them (the static solution of
      # their controls), so that no tap moves unless a disturbance asks for it.
      settle_taps: true
      tap_delay_s: 2.0
    fault_bus: "890"
    fault_r_ohm: 0.001
