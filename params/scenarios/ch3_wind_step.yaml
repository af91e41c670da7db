# THESIS.md §3.7: wind speed step 12 -> 10 m/s (the machine goes from super- to sub-synchronous).
name: ch3_wind_step
description: wind speed step 12 -> 10 m/s
system: smib
duration_s: 20.0
disturbance_s: [1.0, 1.0]
events:
  - {at_s: 1.0, wind_m_s: 10.0}
