# Chapter 4 (IEEE 34-bus feeder, THESIS.md section 4.3): type-1 FLC of the rotor-side current loops.
# Thesis: 7 triangular MFs (NL NM NS ZR PS PM PL) per input and output, universes [-1, 1], 49 rules
# (Table 4.1, verbatim below, PB read as PL), equal weights, min meet / max join, KM type reduction,
# y = (yl + yr) / 2. Centroid type reduction of the aggregated output set on a 101-point grid.
# Choices where the thesis is silent:
# - triangles peak at k/3 with feet on the neighbours' peaks (Figs 4.1-4.2 lost).
# - type-2 FOU: each foot moved out (upper MF) and in (lower MF) by 0.06, lower MF height 0.9.
# - gains: chapter 4 gives none; Table 3.3's gains of the same controller type.
dfig_rsc_controller:
  ros__parameters:
    controller_type: t1flc
    ke: 0.803
    kd: 0.35
    ku: 49.3
    output_min_pu: -1.0
    output_max_pu: 1.0
    derivative_filter_s: 0.0  # unfiltered: with Kd 0.35 s the loop keeps a small limit cycle (README, Choices)
    fls:
      t_norm: min
      type_reduction: centroid
      algorithm: km
      domain_points: 101
      e:
        range: [-1.0, 1.0]
        terms: [NL, NM, NS, ZR, PS, PM, PL]
        NL: {shape: triangle, upper: [-1.333333, -1.0, -0.666667]}
        NM: {shape: triangle, upper: [-1.0, -0.666667, -0.333333]}
        NS: {shape: triangle, upper: [-0.666667, -0.333333, 0.0]}
        ZR: {shape: triangle, upper: [-0.333333, 0.0, 0.333333]}
        PS: {shape: triangle, upper: [0.0, 0.333333, 0.666667]}
        PM: {shape: triangle, upper: [0.333333, 0.666667, 1.0]}
        PL: {shape: triangle, upper: [0.666667, 1.0, 1.333333]}
      de:
        range: [-1.0, 1.0]
        terms: [NL, NM, NS, ZR, PS, PM, PL]
        NL: {shape: triangle, upper: [-1.333333, -1.0, -0.666667]}
        NM: {shape: triangle, upper: [-1.0, -0.666667, -0.333333]}
        NS: {shape: triangle, upper: [-0.666667, -0.333333, 0.0]}
        ZR: {shape: triangle, upper: [-0.333333, 0.0, 0.333333]}
        PS: {shape: triangle, upper: [0.0, 0.333333, 0.666667]}
        PM: {shape: triangle, upper: [0.333333, 0.666667, 1.0]}
        PL: {shape: triangle, upper: [0.666667, 1.0, 1.333333]}
      u:
        range: [-1.0, 1.0]
        terms: [NL, NM, NS, ZR, PS, PM, PL]
        NL: {shape: triangle, upper: [-1.333333, -1.0, -0.666667]}
        NM: {shape: triangle, upper: [-1.0, -0.666667, -0.333333]}
        NS: {shape: triangle, upper: [-0.666667, -0.333333, 0.0]}
        ZR: {shape: triangle, upper: [-0.333333, 0.0, 0.333333]}
        PS: {shape: triangle, upper: [0.0, 0.333333, 0.666667]}
        PM: {shape: triangle, upper: [0.333333, 0.666667, 1.0]}
        PL: {shape: triangle, upper: [0.666667, 1.0, 1.333333]}
      # rows: e terms in order; columns: de terms in order
      rules:
        - "NL NL NL NL NM NS ZR"
        - "NL NL NL NM NS ZR PS"
        - "NL NL NM NS ZR PS PM"
        - "NL NL NM ZR PM PM PL"
        - "NM NS ZR PS PM PL PL"
        - "NS ZR PS PM PL PL PL"
        - "ZR PS PM PL PL PL PL"
