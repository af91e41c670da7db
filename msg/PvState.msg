# Telemetry of a PV array and its inverter (chapter 5), per unit of the inverter rating unless named.
std_msgs/Header header
# Irradiance [W/m^2] and cell temperature [degC]
float64 irradiance_w_m2
float64 temperature_c
# Array DC voltage [V] and current [A]
float64 array_v
float64 array_a
# Active and reactive power to the grid [pu]
float64 p_pu
float64 q_pu
# Terminal voltage magnitude [pu]
float64 voltage_pu
