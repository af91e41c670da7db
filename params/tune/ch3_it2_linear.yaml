# THESIS.md §3.6 as the thesis did it: the fitness is the ISE of the linearized inverter model
# (here the decoupled rotor circuit of the `smib` machine, per axis, sampled every 100 us) for
# a 0.2 pu rotor-current step, scored over 0.3 s. Same genes and GA settings as
# ch3_it2_fault.yaml; much cheaper per evaluation than the nonlinear plant.
controller: params/controllers/ch3_rt_it2flc.yaml
scenario: ch3_three_phase_fault
fitness: {model: linear, step_pu: 0.2, duration_s: 0.3}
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
ga: {population: 20, subpopulations: 2, generations: 100, seed: 1}
