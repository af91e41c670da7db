# Chapter 5 microgrid: interval type-2 FLC of the PV inverter power loops (THESIS.md Table 5.2: Ke 0.9103, Kd 0.52525, Ku 0.47596).
# Thesis: 7 Gaussian MFs on the input and the output (Fig 5.6, lost).
# Choices: the chapter-3 real-time sets (centres at k/3, crossing at 0.5, uncertain mean +-0.04),
# the odd-symmetric rule table, center-of-sets type reduction with EIASC (exact, as KM; faster).
pv_controller:
  ros__parameters:
    controller_type: it2flc
    ke: 0.9103
    kd: 0.52525
    ku: 0.47596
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
