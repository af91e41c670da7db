# Telemetry of a DFIG wind turbine (default 1 kHz), per unit of the machine rating unless named.
std_msgs/Header header
# Stator voltage magnitude [pu]
float64 stator_voltage_pu
# Stator active and reactive power, generated [pu]
float64 stator_p_pu
float64 stator_q_pu
# Active power to the grid: stator + grid-side converter [pu]
float64 total_p_pu
# DC link voltage [pu of nominal]
float64 dc_link_pu
# Rotor current in the PLL (stator-voltage) frame [pu]
float64 rotor_current_d_pu
float64 rotor_current_q_pu
# Stator current magnitude [pu]
float64 stator_current_pu
# Generator speed [pu of synchronous]
float64 speed_pu
# Electromagnetic torque, generated [pu]
float64 torque_pu
# Mechanical power from the turbine [pu]
float64 mechanical_p_pu
# Pitch angle [deg]
float64 pitch_deg
# Wind speed [m/s]
float64 wind_m_s
# Crowbar shorting the rotor; DC chopper conducting
bool crowbar_on
bool chopper_on
