# PV module Kyocera KD240GX-LFB (multicrystalline silicon, 60 cells in series, 240 W at STC;
# datasheet Isc 8.59 A, Voc 36.9 V, Imp 8.06 A, Vmp 29.8 V): its single-diode parameters at
# reference conditions (25 degC, 1000 W/m2) as the CEC module database gives them
# (`Kyocera_Solar_KD240GX_LFB` in pvlib's CECMod, SAM 2018.11.11 r2; the database is published by
# NREL's System Advisor Model under a BSD 3-clause licence, see LICENSE-CEC in this directory).
# Chosen because its short-circuit temperature coefficient, 1.718 mA/degC, is the thesis's
# K_I = 0.0017 A/degC (THESIS.md ch 5, eq 5.5). Band gap and its temperature coefficient: De Soto
# et al. (2006) for silicon, as pvlib's calcparams_desoto.
# The thesis's Tr = 301.18 K belongs to the cell of its source; these parameters were fitted at
# 25 degC, so 25 degC is their reference.
pv_module:
  ros__parameters:
    name: Kyocera_Solar_KD240GX_LFB
    i_l_ref_a: 8.599964
    i_o_ref_a: 8.580804e-11
    r_s_ohm: 0.341548
    r_sh_ref_ohm: 294.439728
    a_ref_v: 1.457577
    alpha_sc_a_per_c: 0.001718
    t_ref_c: 25.0
    g_ref_w_m2: 1000.0
    eg_ref_ev: 1.121
    d_eg_dt_per_k: -0.0002677
