# The island formed by the battery (utility open at 1 s) takes a load step of 0.2 MW + 0.1 Mvar
# at 3 s: its frequency and voltage move down their droops.
name: battery_island_load_step
description: islanded at 1 s, a 0.2 MW + 0.1 Mvar load step in the island at 3 s
system: battery_island
duration_s: 6.0
disturbance_s: [3.0, 3.0]
controllers:
  pi: params/controllers/battery_pi.yaml
events:
  - {at_s: 1.0, breaker: utility, closed: false}
  - {at_s: 3.0, breaker: step_load_breaker, closed: true}
