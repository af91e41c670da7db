# The PV unit alone on a stiff grid: irradiance 1000 -> 600 W/m2 at 2 s (a cloud), back at 12 s.
# At 600 W/m2 the array gives at most about 0.73 MW, less than the 1 MW set point: the power
# reference follows the array down, then back up to the set point.
name: pv_smib_irradiance_step
description: PV irradiance 1000 -> 600 W/m2 at 2 s and back at 12 s (stiff grid)
system: pv_smib
duration_s: 22.0
disturbance_s: [2.0, 2.0]
controllers:
  pi: params/controllers/ch5_pv_pi.yaml
  it2: params/controllers/ch5_pv_it2flc.yaml
events:
  - {at_s: 2.0, irradiance_w_m2: 600.0}
  - {at_s: 12.0, irradiance_w_m2: 1000.0}
