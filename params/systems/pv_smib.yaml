# System `pv_smib`: the chapter-5 PV unit alone, through its transformer to a stiff grid - the
# PV's own test system (the irradiance step, a fault at its terminals) before the microgrid.
# These are the ROS 2 parameters of the /plant node. Where the thesis is silent (it gives the
# model, eqs 5.1-5.13, and the 1.2 MW rating; docs/choices.md says why each):
# - the array: 28 x 179 Kyocera KD240GX-LFB modules (params/pv_modules), 1.204 MW at STC, its
#   maximum power point at 834 V (25 degC), open circuit 1033 V: a 1500 V-class string that
#   keeps the 480 V inverter out of overmodulation up to 60 degC;
# - the inverter: 1.2 MVA, 480 V; LCL filter L1 0.10 pu, L2 0.04 pu, Cf 0.05 pu (5 % reactive
#   power) with a 0.25 pu damping resistor (a third of Cf's reactance at the 1.59 kHz
#   resonance); current loop 200 Hz (internal model control on L1 + L2); DC link 20 mF;
# - the transformer 6 % / 0.6 % on the inverter's rating; the grid: short-circuit ratio 20, X/R 10;
# - the power set point 1 MW (the thesis's PV before islanding), capped at 98 % of the array's
#   maximum power at the present irradiance and temperature.
plant:
  ros__parameters:
    system: pv_smib
    step_s: 50.0e-6
    control_period_s: 100.0e-6
    command_delay_periods: 1
    record_period_s: 0.5e-3
    frequency_hz: 60.0
    fault_r_ohm: 1.0e-3
    grid:
      short_circuit_ratio: 20.0
      x_over_r: 10.0
    pv:
      module_file: params/pv_modules/kyocera_kd240gx_lfb.yaml
      series: 28
      strings: 179
      rating_va: 1.2e6
      v_rms_ll_v: 480.0
      transformer:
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
      current_limit_pu: 1.1
      p_set_pu: 0.833333
      mppt: false
      q_ref_pu: 0.0
      irradiance_w_m2: 1000.0
      temperature_c: 25.0
