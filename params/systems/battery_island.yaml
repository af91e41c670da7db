# System `battery_island`: the chapter-5 battery alone, through its transformer to a point of
# common coupling (PCC) with a local load, and the utility breaker `utility` from the PCC to a
# stiff grid - the battery's own test system (islanding, a load step in the island) before the
# microgrid. These are the ROS 2 parameters of the /plant node. Where the thesis is silent (it
# gives 1 MWh and the droop principle, THESIS.md ch 5.3; docs/choices.md says why each):
# - the pack: 240 x 549 LiFePO4 cells (Tremblay and Dessaint's A123 2.3 Ah cell, the modified
#   Shepherd model): 792 V nominal, 1.0 MWh; SOC limits 0.1-0.95, 1 C charge and discharge;
#   starting at 60 %;
# - the inverter: 1 MVA (the pack's 1 C), 480 V, the PV's LCL filter and 200 Hz current loop;
#   transformer 6 % / 0.6 %; the grid: short-circuit ratio 20 on 1 MVA, X/R 10;
# - connected: grid-following, floating (P = Q = 0); islanded (the utility breaker opens, the
#   intentional-islanding command): grid-forming with P-f droop 1 % per pu (0.6 Hz at full
#   power) and Q-V droop 5 % per pu, P and Q through a 20 ms filter;
# - the loads: 0.5 MW + 0.2 Mvar at the PCC, a step of 0.2 MW + 0.1 Mvar behind
#   `step_load_breaker` (open), both constant impedance.
plant:
  ros__parameters:
    system: battery_island
    step_s: 50.0e-6
    control_period_s: 100.0e-6
    command_delay_periods: 1
    record_period_s: 0.5e-3
    frequency_hz: 60.0
    fault_r_ohm: 1.0e-3
    grid:
      short_circuit_ratio: 20.0
      x_over_r: 10.0
    island:
      load_p_w: 0.5e6
      load_q_var: 0.2e6
      step_load_p_w: 0.2e6
      step_load_q_var: 0.1e6
    battery:
      series: 240
      parallel: 549
      soc: 0.6
      soc_min: 0.1
      soc_max: 0.95
      max_discharge_c: 1.0
      max_charge_c: 1.0
      rating_va: 1.0e6
      v_rms_ll_v: 480.0
      transformer:
        x_pu: 0.06
        r_pu: 0.006
      current_limit_pu: 1.1
      p_ref_pu: 0.0
      q_ref_pu: 0.0
      droop:
        f_pu_per_pu: 0.01
        v_pu_per_pu: 0.05
        power_filter_s: 0.02
