# Chapter 3 real-time study (THESIS.md section 3.7): type-1 FLC of the rotor-side current loops.
# Gains: Table 3.3 (type-1 FLC: Ke 0.803, Kd 0.35, Ku 49.3).
# Thesis: 7 Gaussian MFs on each input and the output, universes [-1, 1].
# Choices where the thesis is silent (Figs 3.12-3.13 lost; no rule table or type reduction given):
# - MF centres evenly spaced at k/3; sigma such that neighbours cross at grade 0.5.
# - type-2 FOU: uncertain mean +-0.04 (a quarter of the MF spacing in all).
# - rules: odd-symmetric consequent = clamp(i + j), Table 4.1 without its irregular ZR row.
# - center-of-sets type reduction with EIASC: exact, the same [yl, yr] as KM (chapter 4's algorithm; tested),
#   and the fastest exact algorithm at this size (benches/fuzzy.rs).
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
      type_reduction: center_of_sets
      algorithm: eiasc
      domain_points: 101
      e:
        range: [-1.0, 1.0]
        terms: [NL, NM, NS, ZR, PS, PM, PL]
        NL: {shape: gaussian, mean: [-1.0, -1.0], sigma: [0.141554, 0.141554]}
        NM: {shape: gaussian, mean: [-0.666667, -0.666667], sigma: [0.141554, 0.141554]}
        NS: {shape: gaussian, mean: [-0.333333, -0.333333], sigma: [0.141554, 0.141554]}
        ZR: {shape: gaussian, mean: [0.0, 0.0], sigma: [0.141554, 0.141554]}
        PS: {shape: gaussian, mean: [0.333333, 0.333333], sigma: [0.141554, 0.141554]}
        PM: {shape: gaussian, mean: [0.666667, 0.666667], sigma: [0.141554, 0.141554]}
        PL: {shape: gaussian, mean: [1.0, 1.0], sigma: [0.141554, 0.141554]}
      de:
        range: [-1.0, 1.0]
        terms: [NL, NM, NS, ZR, PS, PM, PL]
        NL: {shape: gaussian, mean: [-1.0, -1.0], sigma: [0.141554, 0.141554]}
        NM: {shape: gaussian, mean: [-0.666667, -0.666667], sigma: [0.141554, 0.141554]}
        NS: {shape: gaussian, mean: [-0.333333, -0.333333], sigma: [0.141554, 0.141554]}
        ZR: {shape: gaussian, mean: [0.0, 0.0], sigma: [0.141554, 0.141554]}
        PS: {shape: gaussian, mean: [0.333333, 0.333333], sigma: [0.141554, 0.141554]}
        PM: {shape: gaussian, mean: [0.666667, 0.666667], sigma: [0.141554, 0.141554]}
        PL: {shape: gaussian, mean: [1.0, 1.0], sigma: [0.141554, 0.141554]}
      u:
        range: [-1.0, 1.0]
        terms: [NL, NM, NS, ZR, PS, PM, PL]
        NL: {shape: gaussian, mean: [-1.0, -1.0], sigma: [0.141554, 0.141554]}
        NM: {shape: gaussian, mean: [-0.666667, -0.666667], sigma: [0.141554, 0.141554]}
        NS: {shape: gaussian, mean: [-0.333333, -0.333333], sigma: [0.141554, 0.141554]}
        ZR: {shape: gaussian, mean: [0.0, 0.0], sigma: [0.141554, 0.141554]}
        PS: {shape: gaussian, mean: [0.333333, 0.333333], sigma: [0.141554, 0.141554]}
        PM: {shape: gaussian, mean: [0.666667, 0.666667], sigma: [0.141554, 0.141554]}
        PL: {shape: gaussian, mean: [1.0, 1.0], sigma: [0.141554, 0.141554]}
      # rows: e terms in order; columns: de terms in order
      rules:
        - "NL NL NL NL NM NS ZR"
        - "NL NL NL NM NS ZR PS"
        - "NL NL NM NS ZR PS PM"
        - "NL NM NS ZR PS PM PL"
        - "NM NS ZR PS PM PL PL"
        - "NS ZR PS PM PL PL PL"
        - "ZR PS PM PL PL PL PL"
