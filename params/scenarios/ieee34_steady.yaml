# The IEEE 34-bus feeder alone with the published regulator taps held (the OpenDSS
# ControlMode=OFF solution of data/ieee34/golden): the network starts from its phasor power
# flow and runs half a second; `t2grid sim ieee34_steady --buses-csv FILE` writes the
# fundamental phasor of every bus phase over the last cycle, in the golden file's columns.
name: ieee34_steady
description: the IEEE 34-bus feeder alone, published taps held, to its steady state
system: ieee34
system_params:
  feeder: {hold_taps: true}
duration_s: 0.5
