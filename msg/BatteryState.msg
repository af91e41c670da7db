# Telemetry of a battery and its inverter (chapter 5), per unit of the inverter rating unless named.
std_msgs/Header header
# State of charge [0..1]
float64 state_of_charge
# DC voltage [V] and current [A] (positive discharging)
float64 dc_v
float64 dc_a
# Active and reactive power to the grid [pu] (positive discharging)
float64 p_pu
float64 q_pu
# Terminal voltage magnitude [pu]
float64 voltage_pu
