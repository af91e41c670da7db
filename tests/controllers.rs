//! Controllers against analytic responses, the thesis's parameter files, live parameter updates
//! and bad input.

use std::path::{Path, PathBuf};
use t2grid::control::{Controller, ControllerConfig, Dq, DqController, Flc, FlcGains, Pi, PiGains};
use t2grid::fuzzy::{Algorithm, Fls, FlsBuilder, Mf, TNorm, TypeReduction, Variable};
use t2grid::params::{ParamMap, ParamValue};

fn controller_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir("params/controllers")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    files
}

fn load(file: &str) -> DqController {
    let path = Path::new("params/controllers").join(file);
    let (node, map) = t2grid::params::ParamFile::load(&path).unwrap().only_node().unwrap();
    assert!(["dfig_rsc_controller", "pv_controller", "battery_controller"].contains(&node.as_str()));
    DqController::from_params(map).unwrap()
}

#[test]
fn every_thesis_parameter_file_loads_and_runs() {
    let files = controller_files();
    assert!(files.len() >= 12, "{files:?}");
    for f in files {
        let mut c = load(f.file_name().unwrap().to_str().unwrap());
        for k in 0..200 {
            let e = 0.3 * (k as f64 * 0.05).sin();
            let u = c.step(Dq { d: e, q: -e }, 100e-6).unwrap();
            assert!(u.d.is_finite() && u.q.is_finite(), "{f:?}");
        }
    }
}

#[test]
fn table_3_3_gains_are_loaded() {
    let p = load("ch3_rt_it2flc.yaml");
    let get = |k: &str| p.parameters().get(k).and_then(ParamValue::as_f64).unwrap();
    assert_eq!((get("ke"), get("kd"), get("ku")), (0.9, 0.02, 51.0));
    let p = load("ch3_rt_t1flc.yaml");
    let get = |k: &str| p.parameters().get(k).and_then(ParamValue::as_f64).unwrap();
    assert_eq!((get("ke"), get("kd"), get("ku")), (0.803, 0.35, 49.3));
    let p = load("ch3_rt_pi.yaml");
    let get = |k: &str| p.parameters().get(k).and_then(ParamValue::as_f64).unwrap();
    assert_eq!((get("kp"), get("ti_s")), (1.387, 0.02808));
    let rules = load("ch4_it2flc.yaml").fls().unwrap().rules().len();
    assert_eq!(rules, 49);
}

/// A plain type-1 Mamdani system with center-of-sets defuzzification, written independently of
/// the library's IT2 path: y = sum_r f_r c_r / sum_r f_r, f_r = min of the antecedent grades.
fn type1_reference(fls: &Fls, x: [f64; 2]) -> f64 {
    let grid: Vec<f64> = (0..101).map(|j| if j == 100 { 1.0 } else { -1.0 + 0.02 * j as f64 }).collect();
    let centroid = |mf: &Mf| {
        let w: Vec<f64> = grid.iter().map(|&y| mf.eval(y).hi).collect();
        grid.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>() / w.iter().sum::<f64>()
    };
    let (mut num, mut den) = (0.0, 0.0);
    for r in fls.rules() {
        let f = (0..2).map(|i| fls.inputs()[i].terms[r.antecedents[i]].1.eval(x[i]).hi).fold(1.0, f64::min);
        num += f * centroid(&fls.output().terms[r.consequent].1);
        den += f;
    }
    num / den
}

#[test]
fn it2_with_zero_fou_gives_exactly_the_type1_output() {
    let it2 = load("ch3_rt_it2flc.yaml");
    let t1 = load("ch3_rt_t1flc.yaml");
    // Remove the FOU of every term of the IT2 file through the parameters.
    let mut params = it2.parameters().clone();
    let keys: Vec<String> = params.iter().filter(|(k, _)| k.ends_with(".mean")).map(|(k, _)| k.to_string()).collect();
    for k in keys {
        let m = params.get(&k).unwrap().as_f64_array().unwrap();
        let c = 0.5 * (m[0] + m[1]);
        params.set(k, ParamValue::DoubleArray(vec![c, c]));
    }
    let zero_fou = DqController::from_params(params).unwrap();
    let (a, b) = (zero_fou.fls().unwrap(), t1.fls().unwrap());
    let (mut wa, mut wb) = (a.workspace(), b.workspace());
    for i in 0..=40 {
        for j in 0..=40 {
            let x = [-1.0 + 0.05 * i as f64, -1.0 + 0.05 * j as f64];
            let ya = a.eval(&x, &mut wa).unwrap();
            let yb = b.eval(&x, &mut wb).unwrap();
            assert_eq!(ya, yb, "at {x:?}");
            assert_eq!(ya.yl, ya.yr, "zero FOU must give a point, at {x:?}");
            let reference = type1_reference(b, x);
            assert!((ya.y - reference).abs() < 1e-12, "at {x:?}: {} vs independent type-1 {reference}", ya.y);
        }
    }
}

fn surface_is_odd(fls: &Fls) -> f64 {
    let mut ws = fls.workspace();
    let mut worst: f64 = 0.0;
    for i in 0..=50 {
        for j in 0..=50 {
            let x = [-1.0 + 0.04 * i as f64, -1.0 + 0.04 * j as f64];
            let y = fls.eval(&x, &mut ws).unwrap().y;
            let ym = fls.eval(&[-x[0], -x[1]], &mut ws).unwrap().y;
            worst = worst.max((y + ym).abs());
        }
    }
    worst
}

#[test]
fn odd_rule_table_gives_odd_surface() {
    for f in ["ch3_rt_it2flc.yaml", "ch3_rt_t1flc.yaml", "ch3_matlab_it2flc.yaml"] {
        let worst = surface_is_odd(load(f).fls().unwrap());
        assert!(worst < 1e-12, "{f}: |F(x) + F(-x)| up to {worst}");
    }
    // Table 4.1 is not odd (its ZR row: NL NL NM ZR PM PM PL), and the surface shows it.
    let worst = surface_is_odd(load("ch4_it2flc.yaml").fls().unwrap());
    assert!(worst > 0.01, "ch4 surface unexpectedly odd: {worst}");
}

/// First-order plant `T dy/dt = -y + u + d` with a disturbance step `d` at t = 0 and reference 0,
/// under `u = kp e + ki int(e)`, `e = -y`: `z = int(y)` solves `T z'' + (1 + kp) z' + ki z = d`,
/// `z(0) = z'(0) = 0`, so `y(t) = z'(t) = s1 A e^(s1 t) + s2 B e^(s2 t)`.
fn analytic_y(t: f64, tau: f64, kp: f64, ki: f64, d: f64) -> f64 {
    let (a2, a1, a0) = (tau, 1.0 + kp, ki);
    let disc = (a1 * a1 - 4.0 * a2 * a0).sqrt();
    let (s1, s2) = ((-a1 + disc) / (2.0 * a2), (-a1 - disc) / (2.0 * a2));
    let zss = d / a0;
    let a = -zss * s2 / (s2 - s1);
    let b = zss * s1 / (s2 - s1);
    s1 * a * (s1 * t).exp() + s2 * b * (s2 * t).exp()
}

/// Closed loop with the plant integrated exactly over each sample (zero-order hold).
fn closed_loop(mut law: impl FnMut(f64) -> f64, tau: f64, d: f64, dt: f64, t_end: f64) -> Vec<(f64, f64)> {
    let mut y = 0.0;
    let mut out = Vec::new();
    let n = (t_end / dt).round() as usize;
    let decay = (-dt / tau).exp();
    for k in 0..n {
        let u = law(-y);
        y = (u + d) + (y - (u + d)) * decay;
        out.push(((k + 1) as f64 * dt, y));
    }
    out
}

#[test]
fn pi_matches_the_analytic_closed_loop() {
    let (tau, kp, ki, d, dt) = (0.1, 1.0, 5.0, 0.1, 1e-5);
    let mut pi = Pi::new(PiGains { kp, ti_s: kp / ki, output_min_pu: -10.0, output_max_pu: 10.0 });
    let trace = closed_loop(|e| pi.step(e, dt), tau, d, dt, 2.0);
    let peak = trace.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    for &(t, y) in trace.iter().step_by(1000) {
        let exact = analytic_y(t, tau, kp, ki, d);
        assert!((y - exact).abs() < 2e-3 * peak, "t = {t}: {y} vs analytic {exact}");
    }
}

/// Seven triangles with half overlap, product t-norm, height type reduction and the table
/// `clamp(i + j)`: inside |x|, |y| <= 1/3 the fuzzy map is exactly `x + y`, so the FLC is a PI
/// with `kp = Ku Kd`, `ki = Ku Ke`.
fn linear_fls() -> Fls {
    let names = ["NL", "NM", "NS", "ZR", "PS", "PM", "PL"];
    let terms = || -> Vec<(&str, Mf)> {
        names
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let c = -1.0 + i as f64 / 3.0;
                (*n, Mf::triangle([c - 1.0 / 3.0, c, c + 1.0 / 3.0], [c - 1.0 / 3.0, c, c + 1.0 / 3.0], 1.0).unwrap())
            })
            .collect()
    };
    let mut b = FlsBuilder::new(
        vec![Variable::new("e", [-1.0, 1.0], terms()), Variable::new("de", [-1.0, 1.0], terms())],
        Variable::new("u", [-1.0, 1.0], terms()),
    );
    for i in 0..7i32 {
        for j in 0..7i32 {
            let c = (i + j - 6).clamp(-3, 3) + 3;
            b = b.rule(&[names[i as usize], names[j as usize]], names[c as usize], 1.0);
        }
    }
    b.t_norm(TNorm::Product).type_reduction(TypeReduction::Height).algorithm(Algorithm::Ekm).build().unwrap()
}

#[test]
fn linear_fuzzy_map_is_x_plus_y() {
    let fls = linear_fls();
    let mut ws = fls.workspace();
    for i in 0..=20 {
        for j in 0..=20 {
            let x = [-1.0 / 3.0 + i as f64 / 30.0, -1.0 / 3.0 + j as f64 / 30.0];
            let y = fls.eval(&x, &mut ws).unwrap().y;
            assert!((y - (x[0] + x[1])).abs() < 1e-12, "{x:?}: {y}");
        }
    }
}

#[test]
fn flc_matches_the_analytic_closed_loop() {
    let (tau, d, dt) = (0.1, 0.1, 1e-5);
    let (ke, kd, ku) = (0.5, 0.1, 10.0);
    let gains = FlcGains { ke, kd, ku, output_min_pu: -10.0, output_max_pu: 10.0, derivative_filter_s: 0.0 };
    let mut flc = Flc::new(gains, linear_fls());
    let (kp, ki) = (ku * kd, ku * ke);
    let mut max_input: f64 = 0.0;
    let trace = closed_loop(
        |e| {
            let u = flc.step(e, dt).unwrap();
            max_input = max_input.max((ke * e).abs());
            u
        },
        tau,
        d,
        dt,
        2.0,
    );
    assert!(max_input < 1.0 / 3.0);
    let peak = trace.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    for &(t, y) in trace.iter().step_by(1000) {
        let exact = analytic_y(t, tau, kp, ki, d);
        assert!((y - exact).abs() < 2e-3 * peak, "t = {t}: {y} vs analytic {exact}");
    }
}

#[test]
fn every_exact_algorithm_gives_the_same_controller_output() {
    for file in ["ch3_rt_it2flc.yaml", "ch3_matlab_it2flc.yaml", "ch4_it2flc.yaml"] {
        let systems: Vec<DqController> = [Algorithm::Km, Algorithm::Ekm, Algorithm::Eiasc, Algorithm::Exhaustive]
            .iter()
            .map(|a| {
                let mut c = load(file);
                c.set_parameter("fls.algorithm", ParamValue::String(a.name().into())).unwrap();
                c
            })
            .collect();
        let mut ws: Vec<_> = systems.iter().map(|c| c.fls().unwrap().workspace()).collect();
        for i in 0..=30 {
            for j in 0..=30 {
                let x = [-1.0 + i as f64 / 15.0, -1.0 + j as f64 / 15.0];
                let outs: Vec<_> =
                    systems.iter().zip(&mut ws).map(|(c, w)| c.fls().unwrap().eval(&x, w).unwrap()).collect();
                for o in &outs[1..] {
                    assert!(
                        (o.yl - outs[0].yl).abs() < 1e-14 && (o.yr - outs[0].yr).abs() < 1e-14,
                        "{file} at {x:?}: {outs:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn pi_anti_windup_leaves_the_limit_at_once() {
    let mut pi = Pi::new(PiGains { kp: 1.0, ti_s: 0.01, output_min_pu: -1.0, output_max_pu: 1.0 });
    for _ in 0..10_000 {
        assert!(pi.step(2.0, 1e-4) <= 1.0);
    }
    // Without anti-windup the integrator would hold 2 * 100 * 1 s = 200 pu.
    assert!(pi.integral() <= 1.0 + 1e-12, "integrator wound up to {}", pi.integral());
    let u = pi.step(-0.5, 1e-4);
    assert!(u < 1.0, "still saturated after the error changed sign: {u}");
}

#[test]
fn flc_output_is_limited_and_recovers() {
    let gains =
        FlcGains { ke: 1.0, kd: 0.0, ku: 100.0, output_min_pu: -0.5, output_max_pu: 0.5, derivative_filter_s: 0.0 };
    let mut flc = Flc::new(gains, linear_fls());
    for _ in 0..1000 {
        assert!(flc.step(0.2, 1e-3).unwrap() <= 0.5);
    }
    assert_eq!(flc.output(), 0.5);
    assert!(flc.step(-0.2, 1e-3).unwrap() < 0.5);
}

#[test]
fn derivative_filter_follows_a_ramp_with_its_time_constant() {
    let mut f = t2grid::control::DerivativeFilter::default();
    let (dt, tau) = (1e-4, 0.01);
    let mut d = 0.0;
    for k in 0..=1000 {
        d = f.step(2.0 * k as f64 * dt, dt, tau);
    }
    // After the first sample the raw derivative is 2; the filter reaches 2 (1 - e^(-t/tau)).
    let t = 1000.0 * dt;
    let exact = 2.0 * (1.0 - (-t / tau).exp());
    assert!((d - exact).abs() < 0.01, "{d} vs {exact}");
}

#[test]
fn live_parameter_update_takes_effect_and_rejects_bad_values() {
    let mut c = load("ch3_rt_it2flc.yaml");
    let mut reference = c.clone();
    let e = Dq { d: 0.05, q: -0.02 };
    let u0 = c.step(e, 1e-4).unwrap();
    assert_eq!(u0, reference.step(e, 1e-4).unwrap());
    c.set_parameter("ku", ParamValue::Double(102.0)).unwrap();
    let (u1, r1) = (c.step(e, 1e-4).unwrap(), reference.step(e, 1e-4).unwrap());
    // The integrator increment doubles with Ku.
    assert!(((u1.d - u0.d) - 2.0 * (r1.d - u0.d)).abs() < 1e-12, "{u1:?} {r1:?}");

    let before = c.parameters().clone();
    let err = c.set_parameter("ku", ParamValue::Double(-3.0)).unwrap_err();
    assert!(err.to_string().contains("ku") && err.to_string().contains("[0, 1000000]"), "{err}");
    let err = c.set_parameter("ku", ParamValue::String("fast".into())).unwrap_err();
    assert!(err.to_string().contains("expected double"), "{err}");
    let err = c.set_parameter("kq", ParamValue::Double(1.0)).unwrap_err();
    assert!(err.to_string().contains("unknown parameter"), "{err}");
    let err = c.set_parameter("controller_type", ParamValue::String("pi".into())).unwrap_err();
    assert!(err.to_string().contains("read-only"), "{err}");
    let err = c.set_parameter("fls.e.NL.mean", ParamValue::DoubleArray(vec![0.0, -1.0])).unwrap_err();
    assert!(err.to_string().contains("fls.e.NL"), "{err}");
    assert_eq!(c.parameters(), &before, "a rejected value changed the parameters");

    // MF parameters change the map at the next sample; defaults are declared too.
    assert!(c.parameters().get("fls.e.NL.lower_height").is_some());
    let mut moved = c.clone();
    moved.set_parameter("fls.u.PS.mean", ParamValue::DoubleArray(vec![0.5, 0.6])).unwrap();
    let (a, b) = (c.step(e, 1e-4).unwrap(), moved.step(e, 1e-4).unwrap());
    assert_ne!(a, b);
}

fn config_error(text: &str) -> String {
    let map = ParamMap::from_yaml_str(text, Path::new("bad.yaml"), "dfig_rsc_controller").unwrap();
    ControllerConfig::from_params(&map).unwrap_err().to_string()
}

#[test]
fn bad_files_name_the_file_the_key_and_what_was_expected() {
    let base = std::fs::read_to_string("params/controllers/ch3_rt_pi.yaml").unwrap();
    let e = config_error(&base.replace("ti_s: 0.02808", "ti_s: 0.02808\n    kd: 1.0"));
    assert!(e.contains("bad.yaml") && e.contains("`kd`") && e.contains("unknown parameter") && e.contains("kp"), "{e}");
    let e = config_error(&base.replace("kp: 1.387", "kp: [1.387]"));
    assert_eq!(e, "bad.yaml (node dfig_rsc_controller): parameter `kp`: is double_array [1.387], expected double");
    let e = config_error(&base.replace("    kp: 1.387\n", ""));
    assert!(e.contains("`kp`: missing; expected a double in [0, 1000000]"), "{e}");
    let e = config_error(&base.replace("controller_type: pi", "controller_type: fuzzy"));
    assert!(e.contains("\"fuzzy\" is not allowed; expected one of pi | t1flc | it2flc"), "{e}");
    let flc = std::fs::read_to_string("params/controllers/ch3_rt_t1flc.yaml").unwrap();
    let e = config_error(&flc.replace("- \"NL NL NL NL NM NS ZR\"", "- \"NL NL NL NL NM NS XX\""));
    assert!(e.contains("no term `XX`"), "{e}");
    let e = config_error(&flc.replace("shape: gaussian, mean: [-1.0", "shape: gausian, mean: [-1.0"));
    assert!(e.contains("fls.e.NL.shape") && e.contains("gaussian | triangle | trapezoid"), "{e}");
    let e = config_error(
        &flc.replace("NL: {shape: gaussian, mean: [-1.0, -1.0]", "NL: {shape: gaussian, mean: [-1.0, -0.9]"),
    );
    assert!(e.contains("t1flc needs type-1 sets"), "{e}");
    let e = config_error(&flc.replace("sigma: [0.141554, 0.141554]}", "sigma: [0.141554, 0.141554], width: 2}"));
    assert!(e.contains("width") && e.contains("unknown parameter"), "{e}");
}

#[test]
fn nan_errors_are_reported() {
    let mut c = load("ch3_rt_it2flc.yaml");
    let e = c.step(Dq { d: f64::NAN, q: 0.0 }, 1e-4).unwrap_err();
    assert_eq!(e.to_string(), "d-axis error signal is NaN; expected a finite number");
    let e = c.step(Dq { d: 0.0, q: 0.0 }, 0.0).unwrap_err();
    assert!(e.to_string().contains("dt = 0"), "{e}");
}
