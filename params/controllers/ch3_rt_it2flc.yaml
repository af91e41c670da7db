# Chapter 3 real-time study (THESIS.md section 3.7): interval type-2 FLC of the rotor-side current loops.
# Gains: Table 3.3 (type-2 FLC: Ke 0.9, Kd 0.02, Ku 51.0).
# Thesis: 7 Gaussian MFs on each input and the output, universes [-1, 1].
# Choices where the thesis is silent (Figs 3.12-3.13 lost; no rule table or type reduction given):
# - MF centres evenly spaced at k/3; sigma such that neighbours cross at grade 0.5.
# - type-2 FOU: uncertain mean +-0.04 (a quarter of the MF spacing in all).
# - rules: odd-symmetric consequent = clamp(i + j), Table 4.1 without its irregular ZR row.
# - center-of-sets type reduction with EIASC: exact, the same [yl, yr] as KM (chapter 4's algorithm; tested),
#   and the fastest exact algorithm at this size (benches/fuzzy.rs).
dfig_rsc_controller:
  ros__parameters:
    controller_type: it2flc
    ke: 0.9
    kd: 0.02
    ku: 51.0
    output_min_pu: -1.0
    output_max_pu: 1.0
    derivative_filter_s: 0.0
    fls:
      t_norm: min
      type_reduction: center_of_sets
      algorithm: eiasc
      domain_points: 101
      e:
        range: [-1.0, 1.0]
        terms: [NL, NM, NS, ZR, PS, PM, PL]
        NL: {shape: gaussian, mean: [-1.04, -0.96], sigma: [0.141554, 0.141554]}
        NM: {shape: gaussian, mean: [-0.706667, -0.626667], sigma: [0.141554, 0.141554]}
        NS: {shape: gaussian, mean: [-0.373333, -0.293333], sigma: [0.141554, 0.141554]}
        ZR: {shape: gaussian, mean: [-0.04, 0.04], sigma: [0.141554, 0.141554]}
        PS: {shape: gaussian, mean: [0.293333, 0.373333], sigma: [0.141554, 0.141554]}
        PM: {shape: gaussian, mean: [0.626667, 0.706667], sigma: [0.141554, 0.141554]}
        PL: {shape: gaussian, mean: [0.96, 1.04], sigma: [0.141554, 0.141554]}
      de:
        range: [-1.0, 1.0]
        terms: [NL, NM, NS, ZR, PS, PM, PL]
        NL: {shape: gaussian, mean: [-1.04, -0.96], sigma: [0.141554, 0.141554]}
        NM: {shape: gaussian, mean: [-0.706667, -0.626667], sigma: [0.141554, 0.141554]}
        NS: {shape: gaussian, mean: [-0.373333, -0.293333], sigma: [0.141554, 0.141554]}
        ZR: {shape: gaussian, mean: [-0.04, 0.04], sigma: [0.141554, 0.141554]}
        PS: {shape: gaussian, mean: [0.293333, 0.373333], sigma: [0.141554, 0.141554]}
        PM: {shape: gaussian, mean: [0.626667, 0.706667], sigma: [0.141554, 0.141554]}
        PL: {shape: gaussian, mean: [0.96, 1.04], sigma: [0.141554, 0.141554]}
      u:
        range: [-1.0, 1.0]
        terms: [NL, NM, NS, ZR, PS, PM, PL]
        NL: {shape: gaussian, mean: [-1.04, -0.96], sigma: [0.141554, 0.141554]}
        NM: {shape: gaussian, mean: [-0.706667, -0.626667], sigma: [0.141554, 0.141554]}
        NS: {shape: gaussian, mean: [-0.373333, -0.293333], sigma: [0.141554, 0.141554]}
        ZR: {shape: gaussian, mean: [-0.04, 0.04], sigma: [0.141554, 0.141554]}
        PS: {shape: gaussian, mean: [0.293333, 0.373333], sigma: [0.141554, 0.141554]}
        PM: {shape: gaussian, mean: [0.626667, 0.706667], sigma: [0.141554, 0.141554]}
        PL: {shape: gaussian, mean: [0.96, 1.04], sigma: [0.141554, 0.141554]}
      # rows: e terms in order; columns: de terms in order
      rules:
        - "NL NL NL NL NM NS ZR"
        - "NL NL NL NM NS ZR PS"
        - "NL NL NM NS ZR PS PM"
        - "NL NM NS ZR PS PM PL"
        - "NM NS ZR PS PM PL PL"
        - "NS ZR PS PM PL PL PL"
        - "ZR PS PM PL PL PL PL"
