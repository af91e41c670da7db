"""The PV array's single-diode model (src/plant/pv/array.rs) against pvlib's: the module file's
parameters are the CEC database's own, and at seven irradiance and temperature points over the
whole voltage range t2grid's I-V curve equals pvlib's `calcparams_desoto` + `i_from_v` within
0.1 % of the short-circuit current; Isc, Voc and the maximum power point match `singlediode`."""

import csv
import io
import subprocess

import numpy as np
import pvlib
import pytest
import yaml

from conftest import ROOT, T2GRID

MODULE_FILE = ROOT / "params" / "pv_modules" / "kyocera_kd240gx_lfb.yaml"
POINTS = [(1000.0, 25.0), (1200.0, -10.0), (800.0, 45.0), (400.0, 10.0), (200.0, 75.0), (50.0, 25.0), (1000.0, 60.0)]


def module_params():
    return yaml.safe_load(MODULE_FILE.read_text())["pv_module"]["ros__parameters"]


def test_module_file_is_the_cec_database_entry():
    p = module_params()
    cec = pvlib.pvsystem.retrieve_sam("CECMod")[p["name"]]
    for ours, theirs in [("i_l_ref_a", "I_L_ref"), ("i_o_ref_a", "I_o_ref"), ("r_s_ohm", "R_s"),
                         ("r_sh_ref_ohm", "R_sh_ref"), ("a_ref_v", "a_ref"), ("alpha_sc_a_per_c", "alpha_sc")]:
        assert p[ours] == pytest.approx(float(cec[theirs]), rel=1e-9), ours


def t2grid_curve(g, t, series=1, strings=1, points=201):
    out = subprocess.run(
        [str(T2GRID), "pv", "curve", "kyocera_kd240gx_lfb", "--irradiance-w-m2", str(g), "--temperature-c", str(t),
         "--series", str(series), "--strings", str(strings), "--points", str(points)],
        cwd=ROOT, check=True, capture_output=True, text=True)
    rows = list(csv.DictReader(io.StringIO(out.stdout)))
    return (np.array([float(r["v_v"]) for r in rows]), np.array([float(r["i_a"]) for r in rows]), out.stderr)


def pvlib_diode(g, t):
    p = module_params()
    return pvlib.pvsystem.calcparams_desoto(
        g, t, alpha_sc=p["alpha_sc_a_per_c"], a_ref=p["a_ref_v"], I_L_ref=p["i_l_ref_a"], I_o_ref=p["i_o_ref_a"],
        R_sh_ref=p["r_sh_ref_ohm"], R_s=p["r_s_ohm"], EgRef=p["eg_ref_ev"], dEgdT=p["d_eg_dt_per_k"],
        irrad_ref=p["g_ref_w_m2"], temp_ref=p["t_ref_c"])


@pytest.mark.parametrize("g,t", POINTS)
def test_iv_curve_matches_pvlib(g, t):
    v, i, _ = t2grid_curve(g, t)
    il, io, rs, rsh, a = pvlib_diode(g, t)
    theirs = pvlib.pvsystem.i_from_v(v, il, io, rs, rsh, a, method="lambertw")
    sd = pvlib.pvsystem.singlediode(il, io, rs, rsh, a, method="lambertw")
    isc = float(sd["i_sc"])
    worst = np.max(np.abs(i - theirs))
    assert worst < 1e-3 * isc, f"G {g} T {t}: worst |dI| {worst} A against Isc {isc} A"
    assert v[-1] == pytest.approx(float(sd["v_oc"]), rel=1e-6)
    assert i[0] == pytest.approx(isc, rel=1e-6)


@pytest.mark.parametrize("g,t", POINTS)
def test_max_power_point_matches_pvlib(g, t):
    _, _, summary = t2grid_curve(g, t, series=26, strings=193, points=2)
    il, io, rs, rsh, a = pvlib_diode(g, t)
    sd = pvlib.pvsystem.singlediode(il, io, rs, rsh, a, method="lambertw")
    # "... MPP 776.1 V x 1556.2 A = 1207800.0 W"
    p_mp = float(summary.rsplit("=", 1)[1].split()[0])
    assert p_mp == pytest.approx(26 * 193 * float(sd["p_mp"]), rel=1e-5)
