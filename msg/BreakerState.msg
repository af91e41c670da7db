# State of every breaker and fault switch of the plant (transient-local, re-sent on change).
std_msgs/Header header
# Breaker or fault switch names, e.g. "load_breaker", "fault_3ph.a"
string[] names
# True when closed (a fault switch closed = the fault applied)
bool[] closed
