//! `sin` and `cos` of one angle together, inlinable: three rotations a step (the source, the
//! machine frame, the PLL) through libm's `sincos` were a tenth of a plant step.
//!
//! fdlibm's method (Sun Microsystems, freely redistributable, as in every libm since): the
//! angle less the nearest multiple `n pi/2` in two parts (Cody-Waite: `pi/2` as a 33-bit head,
//! so `n * head` is exact for `|n| < 2^20`, plus its tail), then fdlibm's `__kernel_sin` and
//! `__kernel_cos` polynomials on `|r| <= pi/4`, and the quadrant `n mod 4` choosing signs and
//! order. Within 1.2e-16 (an ulp of 1) of libm's results for the angles of a run (tested); beyond `2^20 pi/2`
//! (1.6e6 rad, over an hour at 60 Hz) it falls back to libm.

// fdlibm's constants, digit for digit as published (more digits than an f64 holds).
#![allow(clippy::excessive_precision)]

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
/// The first 33 bits of pi/2 and the rest (fdlibm's `pio2_1`, `pio2_1t`).
const PIO2_HI: f64 = 1.570_796_326_734_125_614_17;
const PIO2_LO: f64 = 6.077_100_506_506_192_249_32e-11;
/// 1.5 * 2^52: adding it rounds to an integer, which then sits in the low mantissa bits.
const ROUND: f64 = 6_755_399_441_055_744.0;
const S: [f64; 6] = [
    -1.666_666_666_666_663_243_48e-1,
    8.333_333_333_322_489_461_24e-3,
    -1.984_126_982_985_794_931_34e-4,
    2.755_731_370_707_006_767_89e-6,
    -2.505_076_025_340_686_341_95e-8,
    1.589_690_995_211_550_102_21e-10,
];
const C: [f64; 6] = [
    4.166_666_666_666_660_190_37e-2,
    -1.388_888_888_887_410_957_49e-3,
    2.480_158_728_947_672_941_78e-5,
    -2.755_731_435_139_066_330_35e-7,
    2.087_572_321_298_174_827_90e-9,
    -1.135_964_755_778_819_482_65e-11,
];

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= 1.6e6 {
        return x.sin_cos();
    }
    let shifted = x * FRAC_2_PI + ROUND;
    let n = shifted - ROUND;
    let r = (x - n * PIO2_HI) - n * PIO2_LO;
    let z = r * r;
    let sin = r + z * r * (S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])))));
    let tail = z * z * (C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5])))));
    let (hz, w) = (0.5 * z, 1.0 - 0.5 * z);
    let cos = w + (((1.0 - w) - hz) + tail);
    match shifted.to_bits() & 3 {
        0 => (sin, cos),
        1 => (cos, -sin),
        2 => (-sin, -cos),
        _ => (-cos, sin),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_libm_over_the_angles_of_a_run() {
        let mut worst: f64 = 0.0;
        // Every 60 Hz angle of an hour-long run at 50 us steps, sampled, both signs.
        for i in 0..2_000_000 {
            let x = (i as f64 * 0.7813) * if i % 2 == 0 { 1.0 } else { -1.0 };
            let ((s, c), (s0, c0)) = (sin_cos(x), x.sin_cos());
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(worst <= 1.2e-16, "differs from libm by up to {worst:e}");
        for x in [0.0, 1e-300, -1e-10, std::f64::consts::FRAC_PI_4, std::f64::consts::PI, 1e5] {
            let ((s, c), (s0, c0)) = (sin_cos(x), x.sin_cos());
            assert!((s - s0).abs() <= 1.2e-16 && (c - c0).abs() <= 1.2e-16, "at {x}: {s} {c} vs {s0} {c0}");
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(2e6), 2e6f64.sin_cos());
        assert!(sin_cos(f64::NAN).0.is_nan());
    }
}
