# The battery alone at a point of common coupling with a 0.5 MW + 0.2 Mvar load: the utility
# breaker opens at 1 s (intentional islanding); the battery, floating until then, takes the
# load and forms the island's voltage and frequency by its droops.
name: battery_island_islanding
description: intentional islanding at 1 s, the battery forming the island (0.5 MW + 0.2 Mvar load)
system: battery_island
duration_s: 4.0
disturbance_s: [1.0, 1.0]
controllers:
  pi: params/controllers/battery_pi.yaml
events:
  - {at_s: 1.0, breaker: utility, closed: false}
