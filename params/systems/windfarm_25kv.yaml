# System `windfarm_25kv`: the thesis's chapter-3 MATLAB study (THESIS.md §3.5): a 9 MW wind farm
# (six 1.5 MW DFIGs, aggregated into one machine of 6 x 1.5 MW / 0.9 = 10 MVA at 575 V) on a
# 25 kV distribution system, a 30 km 25 kV feeder to a 120 kV grid, a load on the 25 kV feeder.
# The ROS 2 parameters of the /plant node; the network is referred to the 575 V side.
# Where the thesis is silent (say which):
# - machine: the MathWorks 1.5 MW DFIG per-unit data (REFERENCES.md §3), the machine of that demo;
# - grid: 120 kV, 2500 MVA short-circuit power (SCR 250 on 10 MVA), X/R 10; grid transformer
#   120/25 kV 47 MVA, 8 % (0.017 pu on 10 MVA); wind-farm transformer 6 %;
# - feeder: the MathWorks wind-farm demo's line data (0.1153 ohm/km, 1.05 mH/km) as a short line:
#   the line's charging (11.33 nF/km, 0.08 Mvar, under 1 % of the rating) is left out - with it a
#   4 kHz LC mode of the feeder, undamped in this model, sits next to the 10 kHz controller sample
#   and the PI loop excites it (set c_f_per_km to 11.33e-9 to see it); load 2 MW + 0.5 Mvar at the
#   wind-farm end of the feeder behind `load_breaker` (the thesis gives no size);
# - DC link 1150 V with the capacitance scaled with the rating (60 mF), chopper 0.33 ohm; the rest
#   as `smib`.
plant:
  ros__parameters:
    system: windfarm_25kv
    step_s: 50.0e-6
    control_period_s: 100.0e-6
    command_delay_periods: 1
    record_period_s: 0.5e-3
    hil:
      enabled: false
      full_scale_pu: 10.0
      bits: 16
    rating_va: 10.0e6
    v_rms_ll_v: 575.0
    frequency_hz: 60.0
    rated_speed_pu: 1.2
    wind_m_s: 12.0
    q_ref_pu: 0.0
    fault_r_ohm: 1.0e-3
    machine:
      rs_pu: 0.023
      lls_pu: 0.18
      lm_pu: 2.9
      rr_pu: 0.016
      llr_pu: 0.16
      pole_pairs: 3.0
    drive_train:
      h_turbine_s: 4.32
      h_generator_s: 0.685
      stiffness_pu_per_rad: 1.11
      damping_pu: 1.5
    grid:
      short_circuit_ratio: 250.0
      x_over_r: 10.0
    transformer:
      x_pu: 0.06
      r_pu: 0.006
    converter:
      rating_fraction: 0.4
      turns_ratio: 0.34
      max_modulation: 1.15
    dc_link:
      v_v: 1150.0
      c_f: 60.0e-3
    gsc:
      choke_l_pu: 0.3
      choke_r_pu: 0.003
      current_pi: [0.83, 5.0]
      dc_voltage_pi: [8.0, 400.0]
    crowbar:
      r_pu: 0.3
      trigger_current_pu: 2.0
      trigger_dc_pu: 1.1
      release_current_pu: 1.2
      min_on_s: 0.06
    chopper:
      on_pu: 1.1
      off_pu: 1.05
      r_ohm: 0.33
    feeder:
      v_rms_ll_v: 25.0e3
      length_km: 30.0
      r_ohm_per_km: 0.1153
      l_h_per_km: 1.05e-3
      c_f_per_km: 0.0
      load_p_w: 2.0e6
      load_q_var: 0.5e6
      grid_transformer_x_pu: 0.017
      grid_transformer_r_pu: 0.0017
