//! Type reduction against published golden values (REFERENCES.md §2: Mendel 2001, Example 9-4 and
//! the uncertain-std vectors, 5 decimals) and against an independent brute-force oracle on
//! thousands of random cases.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use t2grid::fuzzy::reduction::{endpoint, exact_end, reduce, wu_mendel_bounds, End, Points};
use t2grid::fuzzy::{centroid, Algorithm, Mf};

const EXACT: [Algorithm; 4] = [Algorithm::Exhaustive, Algorithm::Km, Algorithm::Ekm, Algorithm::Eiasc];

fn mendel_grid() -> Vec<f64> {
    (0..=100).map(|i| i as f64 / 10.0).collect()
}

#[test]
fn mendel_example_9_4_uncertain_mean() {
    let golden = [
        ([5.0, 5.0], 5.00000, 5.00000),
        ([4.875, 5.125], 4.87498, 5.12502),
        ([4.75, 5.25], 4.74952, 5.25048),
        ([4.625, 5.375], 4.62265, 5.37735),
        ([4.5, 5.5], 4.49285, 5.50715),
        ([4.25, 5.75], 4.21675, 5.78325),
        ([4.0, 6.0], 3.90697, 6.09303),
        ([3.75, 6.25], 3.55194, 6.44806),
        ([3.5, 6.5], 3.15053, 6.84947),
    ];
    let grid = mendel_grid();
    for (mean, cl, cr) in golden {
        let mf = Mf::gaussian(mean, [1.0, 1.0], 1.0).unwrap();
        for alg in EXACT {
            let c = centroid(&mf, &grid, alg).unwrap();
            assert!((c.lo - cl).abs() < 1e-5 && (c.hi - cr).abs() < 1e-5, "{alg:?} {mean:?}: {c:?}");
        }
    }
}

#[test]
fn mendel_uncertain_std() {
    let golden = [([0.75, 1.25], 4.60079, 5.39921), ([0.5, 1.5], 4.18488, 5.81512), ([0.25, 1.0], 4.36400, 5.63600)];
    let grid = mendel_grid();
    for (sigma, cl, cr) in golden {
        let mf = Mf::gaussian([5.0, 5.0], sigma, 1.0).unwrap();
        for alg in EXACT {
            let c = centroid(&mf, &grid, alg).unwrap();
            assert!((c.lo - cl).abs() < 1e-5 && (c.hi - cr).abs() < 1e-5, "{alg:?} {sigma:?}: {c:?}");
        }
    }
}

/// Every vertex of the weight box: the extremes of a linear-fractional function lie at vertices.
fn brute_force(x: &[f64], lo: &[f64], hi: &[f64]) -> (f64, f64) {
    let n = x.len();
    let (mut yl, mut yr) = (f64::INFINITY, f64::NEG_INFINITY);
    for mask in 0u32..(1 << n) {
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..n {
            let w = if mask & (1 << i) != 0 { hi[i] } else { lo[i] };
            num += x[i] * w;
            den += w;
        }
        if den > 0.0 {
            yl = yl.min(num / den);
            yr = yr.max(num / den);
        }
    }
    (yl, yr)
}

/// A random case: negative and positive positions (some repeated), zero weights, sometimes all
/// lower weights zero.
fn random_case(rng: &mut ChaCha8Rng, max_n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = rng.gen_range(1..=max_n);
    let mut x: Vec<f64> = (0..n).map(|_| rng.gen_range(-5.0..5.0)).collect();
    if n > 2 && rng.gen_bool(0.2) {
        x[1] = x[0];
    }
    x.sort_by(f64::total_cmp);
    let all_lower_zero = rng.gen_bool(0.15);
    let mut lo = Vec::with_capacity(n);
    let mut hi = Vec::with_capacity(n);
    for _ in 0..n {
        let h: f64 = if rng.gen_bool(0.15) { 0.0 } else { rng.gen_range(0.0..1.0) };
        let l = if all_lower_zero || rng.gen_bool(0.15) { 0.0 } else { h * rng.gen_range(0.0..=1.0) };
        lo.push(l);
        hi.push(h);
    }
    if hi.iter().all(|&h| h == 0.0) {
        hi[n - 1] = 0.5;
    }
    (x, lo, hi)
}

#[test]
fn exact_algorithms_equal_the_oracle_on_random_cases() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261213);
    let mut identical = 0usize;
    let cases = 5000;
    for case in 0..cases {
        let (x, lo, hi) = random_case(&mut rng, 60);
        let p = Points::new(&x, &lo, &hi);
        let oracle = reduce(Algorithm::Exhaustive, p, p).unwrap();
        let mut all_same = true;
        for alg in EXACT {
            let y = reduce(alg, p, p).unwrap();
            let tol = 1e-12 * (1.0 + oracle.lo.abs().max(oracle.hi.abs()));
            assert!(
                (y.lo - oracle.lo).abs() <= tol && (y.hi - oracle.hi).abs() <= tol,
                "case {case} {alg:?}: {y:?} vs oracle {oracle:?}\nx={x:?}\nlo={lo:?}\nhi={hi:?}"
            );
            all_same &= y == oracle;
        }
        identical += all_same as usize;
        assert!(oracle.lo <= oracle.hi + 1e-12, "case {case}: {oracle:?}");
    }
    // Same switch index -> same sum -> the same bits; only exact ties may pick another switch.
    assert!(identical as f64 >= 0.99 * cases as f64, "only {identical} of {cases} cases bit-identical");
}

#[test]
fn oracle_equals_brute_force_vertex_enumeration() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for case in 0..3000 {
        let (x, lo, hi) = random_case(&mut rng, 12);
        let p = Points::new(&x, &lo, &hi);
        let (bl, br) = brute_force(&x, &lo, &hi);
        let yl = exact_end(Algorithm::Exhaustive, p, End::Left);
        let yr = exact_end(Algorithm::Exhaustive, p, End::Right);
        assert!((yl - bl).abs() < 1e-12 && (yr - br).abs() < 1e-12, "case {case}: [{yl}, {yr}] vs [{bl}, {br}]");
    }
}

#[test]
fn negative_outputs_do_not_stop_km_early() {
    // A KM stop test written as |y'| - |y''| < eps stops after one step here (REFERENCES.md §1).
    let x = [-1.0, -0.8, -0.6, -0.4, -0.2];
    let lo = [0.1, 0.1, 0.1, 0.1, 0.1];
    let hi = [1.0, 1.0, 1.0, 1.0, 1.0];
    let p = Points::new(&x, &lo, &hi);
    let (bl, br) = brute_force(&x, &lo, &hi);
    for alg in EXACT {
        let y = reduce(alg, p, p).unwrap();
        assert!((y.lo - bl).abs() < 1e-14 && (y.hi - br).abs() < 1e-14, "{alg:?}: {y:?}");
    }
}

#[test]
fn wu_mendel_bounds_contain_the_exact_ends_and_use_the_max_inner_bound() {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for case in 0..3000 {
        let (x, lo, hi) = random_case(&mut rng, 30);
        if lo.iter().sum::<f64>() == 0.0 {
            continue;
        }
        let p = Points::new(&x, &lo, &hi);
        let b = wu_mendel_bounds(p, p).unwrap();
        let exact = reduce(Algorithm::Exhaustive, p, p).unwrap();
        let eps = 1e-12;
        assert!(b.yl_outer <= exact.lo + eps && exact.lo <= b.yl_inner + eps, "case {case} yl: {b:?} {exact:?}");
        assert!(b.yr_inner <= exact.hi + eps && exact.hi <= b.yr_outer + eps, "case {case} yr: {b:?} {exact:?}");
        let avg = |w: &[f64]| x.iter().zip(w).map(|(a, b)| a * b).sum::<f64>() / w.iter().sum::<f64>();
        assert_eq!(b.yr_inner, avg(&lo).max(avg(&hi)), "case {case}");
        assert_eq!(b.yl_inner, avg(&lo).min(avg(&hi)), "case {case}");
    }
    // A case where min and max differ: the inner bound of yr is the larger average.
    let x = [0.0, 1.0];
    let (lo, hi) = ([0.5, 0.1], [0.6, 0.9]);
    let p = Points::new(&x, &lo, &hi);
    let b = wu_mendel_bounds(p, p).unwrap();
    assert_eq!(b.yr_inner, 0.9 / 1.5);
    assert!(b.yr_inner > 0.1 / 0.6);
}

#[test]
fn nie_tan_is_the_closed_form() {
    let x = [-0.5, 0.1, 0.9];
    let (lo, hi) = ([0.2, 0.0, 0.4], [0.5, 0.3, 0.6]);
    let p = Points::new(&x, &lo, &hi);
    let y = reduce(Algorithm::NieTan, p, p).unwrap();
    let expect = (-0.5 * 0.7 + 0.1 * 0.3 + 0.9 * 1.0) / 2.0;
    assert!((y.lo - expect).abs() < 1e-15 && y.lo == y.hi);
}

#[test]
fn endpoint_of_zero_fou_is_the_type1_average() {
    let x = [-0.3, 0.2, 0.8];
    let w = [0.4, 0.9, 0.1];
    let p = Points::new(&x, &w, &w);
    let t1 = (x[0] * w[0] + x[1] * w[1] + x[2] * w[2]) / (w[0] + w[1] + w[2]);
    for alg in EXACT {
        let y = reduce(alg, p, p).unwrap();
        assert_eq!((y.lo, y.hi), (t1, t1), "{alg:?}");
    }
    assert_eq!(endpoint(p, 1, End::Left), t1);
}
