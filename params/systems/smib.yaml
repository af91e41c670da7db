# System `smib`: the thesis's real-time chapter-3 case (THESIS.md §3.7): a 2 MW, 0.69 kV, 60 Hz
# DFIG through a transformer to a 230 kV grid, converter rated 40 %, rated speed 1.2 pu, crowbar.
# These are the ROS 2 parameters of the /plant node. The network is modelled on the 690 V side:
# the 230 kV grid is its Thevenin equivalent referred through the transformer.
# Where the thesis is silent (say which):
# - machine: MathWorks 1.5 MW DFIG per-unit data (REFERENCES.md §3) on the 2 MW base;
# - turns ratio 0.34 (Abad et al.'s 2 MW machine): with 1150 V DC and space-vector modulation
#   the rotor-side converter reaches 0.40 pu rotor voltage (referred) - the 40 % rating;
# - DC link 1150 V / 10 mF, grid-side choke 0.3 pu / 0.003 pu of the converter rating, grid-side
#   PI gains (current 0.83 / 5, DC voltage 8 / 400): REFERENCES.md §3 (MathWorks demo);
# - grid: short-circuit ratio 20, X/R 10 (a strong 230 kV grid); transformer 6 % / 0.6 %;
# - crowbar 0.3 pu, on above 2 pu rotor current or 1.1 pu DC voltage, off below 1.2 pu after
#   60 ms; DC chopper 2 ohm between 1.1 and 1.05 pu.
plant:
  ros__parameters:
    system: smib
    step_s: 50.0e-6
    control_period_s: 100.0e-6
    command_delay_periods: 1
    record_period_s: 0.5e-3
    # The thesis's analog link (16-bit GTAO / GTAI, +-10 V): errors and commands quantized on the
    # way; off by default. full_scale_pu: the signal at 10 V (errors reach 5 pu in a fault).
    hil:
      enabled: false
      full_scale_pu: 10.0
      bits: 16
    rating_va: 2.0e6
    v_rms_ll_v: 690.0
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
      short_circuit_ratio: 20.0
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
      c_f: 10.0e-3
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
      r_ohm: 2.0
