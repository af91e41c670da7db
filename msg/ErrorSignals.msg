# Control errors of one converter loop, plant -> controller, every control period
# (reference minus measurement, after the plant's reference calculator), per unit.
std_msgs/Header header
# Sample number k: the controller answers with VoltageCommand seq k (lockstep).
uint64 seq
# d-axis error [pu]
float64 d
# q-axis error [pu]
float64 q
