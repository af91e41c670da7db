# Control errors of one converter loop, plant -> controller, every control period
# (reference minus measurement, after the plant's reference calculator), per unit.
std_msgs/Header header
# Sample number k: the controller answers with VoltageCommand seq k (lockstep). seq 0 is the
# start-up handshake: d and q then carry the command that holds the plant's initial steady state;
# the controller presets its integrators to it and echoes it. A repeated seq is answered again
# with the same command (the plant re-sends until answered).
uint64 seq
# d-axis error [pu]
float64 d
# q-axis error [pu]
float64 q
