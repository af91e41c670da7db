# System `ieee34_microgrid`: THESIS.md chapter 5 - the IEEE 34-node feeder of `ieee34` (the same
# data, regulators and capacitors: params/systems/ieee34.yaml, data/ieee34) as a microgrid, with
# the DFIG at bus 848, the PV at 832 and the battery at 890, each through its transformer, and
# the utility breaker `utility` between the utility's 69 kV source and the substation (bus 800,
# the point of common coupling). These are the ROS 2 parameters of the /plant node. Loops, in
# order: dfig/rsc, pv/inverter, battery/inverter.
# Where the thesis is silent or inconsistent (docs/choices.md says why each):
# - the DFIG: "1 MW": `ieee34_dfig`'s per-unit machine rated 1.111 MVA (1 MW at 0.9 power
#   factor) at 12 m/s, unity power factor; its loop is the rotor-current loop of chapters 3 and 4
#   with the chapter-5 gains (Tables 5.1 and 5.2); its transformer 2 MVA as the thesis says, but
#   24.9/0.69 kV (the thesis's 4.16 kV winding cannot join the 24.9 kV bus 848);
# - the PV: `pv_smib`'s array, inverter and filter (1.2 MW at STC), set to 1 MW (the thesis's
#   "PV and DFIG 1 MW each" before islanding); its transformer 24.9 kV/480 V, 6 % on 1.2 MVA;
# - the battery: `battery_island`'s pack (1 MWh) on a 2 MVA inverter (the island's reactive
#   power), floating while the utility is connected, grid-forming with droops of 1 % (P-f) and
#   5 % (Q-V) once the utility breaker opens; bus 890 is a 4.16 kV bus: its transformer
#   4.16 kV/480 V, 6 % on 2 MVA;
# - the PV's and the battery's PLLs 5 Hz (the island is a weak grid);
# - the grid's share: with the feeder's published loads (1.77 MW + 1.04 Mvar) and 2 MW of
#   generation the substation would export 0.14 MW; the thesis's 0.5 MW import needs more load:
#   every load at 1.35 times its published power (`feeder.load_scale`);
# - the chapter-5 fault (near bus 832) is at 832 through 35 ohm (`fault_bus`, `fault_r_ohm`):
#   the thesis gives no fault impedance; a bolted fault there leaves 832 at no voltage where
#   the thesis's PV bus keeps 0.43-0.5 pu, and 35 ohm leaves it about 0.45 pu;
# - the PV's trip (ch5_pv_outage) blocks its inverter (input pv.in_service): its current held
#   at zero, its filter capacitor left on the bus.
plant:
  ros__parameters:
    system: ieee34_microgrid
    step_s: 50.0e-6
    control_period_s: 100.0e-6
    command_delay_periods: 1
    record_period_s: 0.5e-3
    frequency_hz: 60.0
    feeder:
      script: data/ieee34/opendss_34bus/Run_IEEE34Mod2.dss
      hold_taps: false
      # The regulators start at the taps their controls settle at with every unit in.
      settle_taps: true
      tap_delay_s: 2.0
      # Every load at 1.35 times its published power (its power factor kept): with 2 MW of
      # generation, the grid then supplies the thesis's 0.5 MW (the published loads give an export).
      load_scale: 1.35
    fault_bus: "832"
    fault_r_ohm: 35.0
    dfig:
      bus: "848"
      rating_va: 1.1111e6
      v_rms_ll_v: 690.0
      rated_speed_pu: 1.02
      wind_m_s: 12.0
      q_ref_pu: 0.0
      turbine:
        power_at_base_wind_pu: 0.9
      transformer:
        rating_va: 2.0e6
        hv_v_rms_ll_v: 24.9e3
        x_pu: 0.06
        r_pu: 0.006
      converter:
        rating_fraction: 0.4
      dc_link:
        v_v: 1500.0
    pv:
      bus: "832"
      module_file: params/pv_modules/kyocera_kd240gx_lfb.yaml
      series: 28
      strings: 179
      rating_va: 1.2e6
      v_rms_ll_v: 480.0
      transformer:
        hv_v_rms_ll_v: 24.9e3
        x_pu: 0.06
        r_pu: 0.006
      filter:
        l1_x_pu: 0.10
        l1_r_pu: 0.005
        l2_x_pu: 0.04
        l2_r_pu: 0.005
        cf_b_pu: 0.05
        cf_damping_r_pu: 0.25
      dc_link_c_f: 0.02
      max_modulation: 1.15
      current_loop_hz: 200.0
      # 5 Hz, not pv_smib's 20 Hz: in the island the PV sits at the weak end of the feeder, and
      # a 20 Hz PLL there swings with the battery's voltage loop (an 18 Hz oscillation).
      pll_hz: 5.0
      current_limit_pu: 1.1
      p_set_pu: 0.833333
      mppt: false
      q_ref_pu: 0.0
      irradiance_w_m2: 1000.0
      temperature_c: 25.0
    battery:
      bus: "890"
      series: 240
      parallel: 549
      soc: 0.6
      soc_min: 0.1
      soc_max: 0.95
      max_discharge_c: 1.0
      max_charge_c: 1.0
      # 2 MVA, not battery_island's 1 MVA: the island needs the utility's 0.5 MW and about
      # 0.6 Mvar, and a 1 MVA inverter at the island's 0.9 pu runs into its current limit (the
      # pack still limits the active power to 1 C, 1 MW).
      rating_va: 2.0e6
      v_rms_ll_v: 480.0
      pll_hz: 5.0
      transformer:
        hv_v_rms_ll_v: 4.16e3
        x_pu: 0.06
        r_pu: 0.006
      current_limit_pu: 1.1
      p_ref_pu: 0.0
      q_ref_pu: 0.0
      droop:
        f_pu_per_pu: 0.01
        v_pu_per_pu: 0.05
        power_filter_s: 0.02
