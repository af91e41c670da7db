# Fundamental voltage of every bus phase (RMS magnitude and angle over the last cycle).
std_msgs/Header header
# One entry per bus phase, e.g. "848.a"
string[] names
# RMS magnitude [pu of the bus's line-to-neutral base]
float64[] v_pu
# Angle relative to the reference bus's phase a [deg]
float64[] angle_deg
