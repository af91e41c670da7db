# Chapter 3 MATLAB study (THESIS.md ch 3, section 3.4): interval type-2 FLC of the rotor-side current loops.
# Thesis: 3 Gaussian MFs per input, 5 for the output, universes [-1, 1], 9 rules (Table 3.1),
# min meet / max join / min implication, height type reduction (with EIASC: exact, the same as KM, faster).
# Choices where the thesis lost the values (Figs 3.6-3.7 and Table 3.1 did not survive extraction):
# - MF centres evenly spaced; sigma such that neighbours cross at grade 0.5.
# - type-2 FOU: uncertain mean, +-0.1 around each input centre, +-0.05 around each output centre
#   (a FOU a fifth of the MF spacing: wide enough to smooth the surface, not so wide it flattens it).
# - rules: the odd-symmetric table consequent = clamp(i + j) (the 3x3 version of Table 4.1).
# - gains: the MATLAB study gives none; Table 3.3's real-time gains of the same controller type.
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
      type_reduction: height
      algorithm: eiasc
      domain_points: 101
      e:
        range: [-1.0, 1.0]
        terms: [NL, ZR, PL]
        NL: {shape: gaussian, mean: [-1.1, -0.9], sigma: [0.424661, 0.424661]}
        ZR: {shape: gaussian, mean: [-0.1, 0.1], sigma: [0.424661, 0.424661]}
        PL: {shape: gaussian, mean: [0.9, 1.1], sigma: [0.424661, 0.424661]}
      de:
        range: [-1.0, 1.0]
        terms: [NL, ZR, PL]
        NL: {shape: gaussian, mean: [-1.1, -0.9], sigma: [0.424661, 0.424661]}
        ZR: {shape: gaussian, mean: [-0.1, 0.1], sigma: [0.424661, 0.424661]}
        PL: {shape: gaussian, mean: [0.9, 1.1], sigma: [0.424661, 0.424661]}
      u:
        range: [-1.0, 1.0]
        terms: [NL, NM, ZR, PM, PL]
        NL: {shape: gaussian, mean: [-1.05, -0.95], sigma: [0.21233, 0.21233]}
        NM: {shape: gaussian, mean: [-0.55, -0.45], sigma: [0.21233, 0.21233]}
        ZR: {shape: gaussian, mean: [-0.05, 0.05], sigma: [0.21233, 0.21233]}
        PM: {shape: gaussian, mean: [0.45, 0.55], sigma: [0.21233, 0.21233]}
        PL: {shape: gaussian, mean: [0.95, 1.05], sigma: [0.21233, 0.21233]}
      # rows: e terms in order; columns: de terms in order
      rules:
        - "NL NM ZR"
        - "NM ZR PM"
        - "ZR PM PL"
