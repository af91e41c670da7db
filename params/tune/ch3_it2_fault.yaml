# THESIS.md §3.6: the type-2 FLC's MF centres tuned by a genetic algorithm, the fitness being
# the ISE of the rotor-current errors. The thesis tuned 9 genes (6 for the inputs, 3 for the
# output) on a linearized inverter model; here the same count - three centres per variable,
# the negative side mirrored so that the sets stay symmetric - on the full nonlinear plant over
# the 0.6 s after the chapter-3 fault (from 1.15 s: the fault is cleared at 1.08 s and the
# crowbar holds the rotor at least 60 ms, while no controller acts). GA settings: Table 3.2 (population 20 in two
# subpopulations of 10, elite 2, crossover 0.8, migration forward every 20 generations,
# fraction 0.2, 100 generations: 2020 evaluations). The gene bounds do not overlap, so the
# terms keep their order (PS < PM < PL).
controller: params/controllers/ch3_rt_it2flc.yaml
scenario: ch3_three_phase_fault
window_s: [1.15, 1.75]
genes:
  - {name: fls.e.PS.centre, min: 0.1, max: 0.45, mirror: fls.e.NS.centre}
  - {name: fls.e.PM.centre, min: 0.45, max: 0.8, mirror: fls.e.NM.centre}
  - {name: fls.e.PL.centre, min: 0.8, max: 1.1, mirror: fls.e.NL.centre}
  - {name: fls.de.PS.centre, min: 0.1, max: 0.45, mirror: fls.de.NS.centre}
  - {name: fls.de.PM.centre, min: 0.45, max: 0.8, mirror: fls.de.NM.centre}
  - {name: fls.de.PL.centre, min: 0.8, max: 1.1, mirror: fls.de.NL.centre}
  - {name: fls.u.PS.centre, min: 0.1, max: 0.45, mirror: fls.u.NS.centre}
  - {name: fls.u.PM.centre, min: 0.45, max: 0.8, mirror: fls.u.NM.centre}
  - {name: fls.u.PL.centre, min: 0.8, max: 1.1, mirror: fls.u.NL.centre}
ga: {population: 20, subpopulations: 2, generations: 100, elite: 2, crossover_fraction: 0.8, migration_interval: 20, migration_fraction: 0.2, seed: 1}
