# Controller output of one converter loop, controller -> plant, before the plant adds the
# decoupling terms (THESIS.md eqs 3.21-3.22), per unit.
std_msgs/Header header
# The seq of the ErrorSignals this command answers.
uint64 seq
# d-axis command [pu]
float64 d
# q-axis command [pu]
float64 q
