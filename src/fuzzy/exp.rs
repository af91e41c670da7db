//! `e^a` for `a <= 0` (the Gaussian grades, most of an FLC evaluation's cost), inlinable and
//! branch-free so that a loop of them vectorizes (libm's `exp` is an out-of-line call).
//!
//! Cody-Waite reduction `a = n ln2 + r`, `|r| <= ln2 / 2` (`n` rounded by the 1.5 * 2^52 trick),
//! the degree-13 Taylor polynomial of `e^r` in Estrin form (truncation below 5e-18), and `2^n`
//! built in the exponent bits: within 2 ulp of `f64::exp`. Returns 0 below -708 (where `e^a`
//! leaves the normal range: a grade under 1e-307 is zero here) and for NaN.

/// `e^a` for `a <= 0` (module docs).
#[inline(always)]
pub(crate) fn exp_nonpositive(a: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    const C: [f64; 14] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let in_range = a >= -708.0;
    let x = if in_range { a } else { -708.0 };
    let shifted = x * std::f64::consts::LOG2_E + ROUND;
    let n = shifted - ROUND;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let p01 = C[0] + C[1] * r;
    let p23 = C[2] + C[3] * r;
    let p45 = C[4] + C[5] * r;
    let p67 = C[6] + C[7] * r;
    let p89 = C[8] + C[9] * r;
    let p1011 = C[10] + C[11] * r;
    let p1213 = C[12] + C[13] * r;
    let p = (p01 + r2 * p23) + r4 * (p45 + r2 * p67) + r8 * ((p89 + r2 * p1011) + r4 * p1213);
    // The low 12 bits of `shifted` hold n (two's complement); n + 1023 is the biased exponent.
    let scale = f64::from_bits(shifted.to_bits().wrapping_add(1023) << 52);
    if in_range {
        p * scale
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_std_within_two_ulp() {
        let mut worst: f64 = 0.0;
        for i in 0..=2_000_000 {
            let a = -708.0 * (i as f64 / 2_000_000.0).powi(2);
            let (fast, exact) = (exp_nonpositive(a), a.exp());
            worst = worst.max(((fast - exact) / exact).abs());
        }
        assert!(worst <= 2.0 * f64::EPSILON, "relative error up to {worst:e}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert_eq!(exp_nonpositive(-800.0), 0.0);
        assert_eq!(exp_nonpositive(f64::NAN), 0.0);
    }
}
