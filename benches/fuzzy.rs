//! Fuzzy-core benchmarks (targets: 7x7 IT2 Gaussian FLC with center-of-sets type
//! reduction under 0.5 us, the 3x3 under 0.2 us, a 101-point centroid under 5 us; the thesis's
//! DS1104 had a 50 us sample).
//!
//! Run: `cargo bench --bench fuzzy`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use t2grid::control::{Controller, Dq, DqController};
use t2grid::fuzzy::reduction::{reduce, Points};
use t2grid::fuzzy::{Algorithm, Fls, Mf};
use t2grid::params::{ParamFile, ParamValue};

const INPUTS: usize = 64;

fn controller(file: &str) -> DqController {
    let (_, map) = ParamFile::load(format!("params/controllers/{file}").as_ref()).unwrap().only_node().unwrap();
    DqController::from_params(map).unwrap()
}

fn with(file: &str, key: &str, value: &str) -> DqController {
    let mut c = controller(file);
    c.set_parameter(key, ParamValue::String(value.into())).unwrap();
    c
}

/// Inputs sweeping the universe so that every branch of the MFs and of type reduction is hit;
/// [`INPUTS`] of them, a power of two so that cycling through them is a mask, not a division.
fn inputs() -> Vec<[f64; 2]> {
    (0..INPUTS)
        .map(|k| {
            let t = k as f64 / 64.0 * std::f64::consts::TAU;
            [0.9 * t.sin(), 0.7 * (2.0 * t).cos()]
        })
        .collect()
}

fn bench_fls(c: &mut Criterion, name: &str, fls: &Fls) {
    let xs = inputs();
    let mut ws = fls.workspace();
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = (k + 1) & (INPUTS - 1);
            black_box(fls.eval(black_box(&xs[k]), &mut ws).unwrap())
        })
    });
}

fn fuzzy(c: &mut Criterion) {
    for alg in Algorithm::ALL {
        let ctl = with("ch3_rt_it2flc.yaml", "fls.algorithm", alg.name());
        bench_fls(c, &format!("it2_7x7_gaussian_cos_{}", alg.name()), ctl.fls().unwrap());
    }
    bench_fls(c, "t1_7x7_gaussian_cos_eiasc", controller("ch3_rt_t1flc.yaml").fls().unwrap());
    for alg in ["km", "eiasc"] {
        let height3 = with("ch3_matlab_it2flc.yaml", "fls.algorithm", alg);
        bench_fls(c, &format!("it2_3x3_gaussian_height_{alg}"), height3.fls().unwrap());
        let mut cos3 = with("ch3_matlab_it2flc.yaml", "fls.type_reduction", "center_of_sets");
        cos3.set_parameter("fls.algorithm", ParamValue::String(alg.into())).unwrap();
        bench_fls(c, &format!("it2_3x3_gaussian_cos_{alg}"), cos3.fls().unwrap());
    }
    bench_fls(c, "it2_7x7_triangle_centroid101_km", controller("ch4_it2flc.yaml").fls().unwrap());
    let ekm = with("ch4_it2flc.yaml", "fls.algorithm", "ekm");
    bench_fls(c, "it2_7x7_triangle_centroid101_ekm", ekm.fls().unwrap());
    let tri_cos = with("ch4_it2flc.yaml", "fls.type_reduction", "center_of_sets");
    bench_fls(c, "it2_7x7_triangle_cos_km", tri_cos.fls().unwrap());
    let gauss_centroid = with("ch3_rt_it2flc.yaml", "fls.type_reduction", "centroid");
    bench_fls(c, "it2_7x7_gaussian_centroid101_km", gauss_centroid.fls().unwrap());

    // The type reduction alone of one 101-point IT2 set (Mendel's Example 9-4 set).
    let grid: Vec<f64> = (0..=100).map(|i| i as f64 / 10.0).collect();
    let mf = Mf::gaussian([4.5, 5.5], [1.0, 1.0], 1.0).unwrap();
    let lo: Vec<f64> = grid.iter().map(|&x| mf.eval(x).lo).collect();
    let hi: Vec<f64> = grid.iter().map(|&x| mf.eval(x).hi).collect();
    for alg in [Algorithm::Km, Algorithm::Ekm, Algorithm::Eiasc] {
        c.bench_function(&format!("centroid_101pt_{}", alg.name()), |b| {
            b.iter(|| {
                let p = Points::new(black_box(&grid), black_box(&lo), black_box(&hi));
                black_box(reduce(alg, p, p))
            })
        });
    }

    // One sample of the two-axis controller (two FLC evaluations, derivative, integrator).
    let mut ctl = controller("ch3_rt_it2flc.yaml");
    let xs = inputs();
    let mut k = 0;
    c.bench_function("it2flc_dq_controller_step", |b| {
        b.iter(|| {
            k = (k + 1) & (INPUTS - 1);
            black_box(ctl.step(Dq { d: 0.2 * xs[k][0], q: 0.2 * xs[k][1] }, 100e-6).unwrap())
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = fuzzy
}
criterion_main!(benches);
