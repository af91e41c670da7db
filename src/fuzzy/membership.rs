//! Interval type-2 membership functions; type-1 is the zero-FOU case of each shape.
//!
//! Shapes (Mendel 2001, *Uncertain Rule-Based Fuzzy Logic Systems*, ch. 3; `docs/models/it2_fls.md`):
//! - Gaussian with an uncertain mean `[m1, m2]` and/or an uncertain standard deviation `[s1, s2]`.
//!   UMF: `N(x; m1, s2)` left of `m1`, 1 on `[m1, m2]`, `N(x; m2, s2)` right of `m2`.
//!   LMF: `h * min(N(x; m1, s1), N(x; m2, s1))`. With `m1 = m2` this is the uncertain-std set
//!   (UMF `N(m, s2)`, LMF `N(m, s1)`); with `s1 = s2` the uncertain-mean set of Mendel's Example 9-4.
//! - Trapezoid `(a, b, c, d)` for the UMF and another for the LMF, with LMF height `h`; a triangle is
//!   the trapezoid with `b = c`.

use super::exp::exp_nonpositive;
use super::{BuildError, Interval};

/// An interval type-2 membership function (type-1 when its FOU is empty). Built by the
/// validating constructors ([`Mf::gaussian`], [`Mf::triangle`], [`Mf::trapezoid`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Mf {
    /// Gaussian with mean in `[mean[0], mean[1]]` and standard deviation in `[sigma[0], sigma[1]]`.
    #[non_exhaustive]
    Gaussian {
        /// Uncertain mean `[m1, m2]`, `m1 <= m2`.
        mean: [f64; 2],
        /// Uncertain standard deviation `[s1, s2]`, `0 < s1 <= s2`.
        sigma: [f64; 2],
        /// Height of the lower MF, `(0, 1]`.
        lower_height: f64,
        /// Derived: `-1 / (2 s1^2)` and `-1 / (2 s2^2)`, so a grade is one multiply and one exp.
        exponent_scale: [f64; 2],
    },
    /// Trapezoid (triangle when `b = c`) for the UMF and the LMF.
    #[non_exhaustive]
    Trapezoid {
        /// UMF corners `a <= b <= c <= d`.
        upper: [f64; 4],
        /// LMF corners `a <= b <= c <= d`, inside the UMF.
        lower: [f64; 4],
        /// Height of the lower MF, `(0, 1]`.
        lower_height: f64,
    },
}

fn invalid(what: String) -> BuildError {
    BuildError::InvalidMf { what }
}

fn check_height(h: f64) -> Result<(), BuildError> {
    if h > 0.0 && h <= 1.0 {
        Ok(())
    } else {
        Err(invalid(format!("lower_height {h} is outside (0, 1]")))
    }
}

fn check_corners(name: &str, p: [f64; 4]) -> Result<(), BuildError> {
    let ordered = p.windows(2).all(|w| w[0] <= w[1]);
    if p.iter().all(|v| v.is_finite()) && ordered && p[0] < p[3] {
        Ok(())
    } else {
        Err(invalid(format!("{name} corners {p:?} must be finite, non-decreasing and span a non-empty interval")))
    }
}

/// `exp(-(x - m)^2 / (2 s^2))` with `k = -1 / (2 s^2)`.
#[inline]
fn gauss(x: f64, m: f64, k: f64) -> f64 {
    let d = x - m;
    exp_nonpositive(k * d * d)
}

/// Trapezoid grade; vertical edges (`a = b` or `c = d`) are allowed.
#[inline]
fn trapezoid(x: f64, [a, b, c, d]: [f64; 4]) -> f64 {
    if x < a || x > d {
        0.0
    } else if x < b {
        (x - a) / (b - a)
    } else if x <= c {
        1.0
    } else {
        (d - x) / (d - c)
    }
}

impl Mf {
    /// A Gaussian IT2 MF (type-1 when `mean[0] == mean[1]`, `sigma[0] == sigma[1]`, height 1).
    pub fn gaussian(mean: [f64; 2], sigma: [f64; 2], lower_height: f64) -> Result<Self, BuildError> {
        if !(mean.iter().all(|v| v.is_finite()) && mean[0] <= mean[1]) {
            return Err(invalid(format!("gaussian mean {mean:?} must be finite with m1 <= m2")));
        }
        if !(sigma.iter().all(|v| v.is_finite()) && sigma[0] > 0.0 && sigma[0] <= sigma[1]) {
            return Err(invalid(format!("gaussian sigma {sigma:?} must be finite with 0 < s1 <= s2")));
        }
        check_height(lower_height)?;
        let exponent_scale = sigma.map(|s| -0.5 / (s * s));
        // A sigma whose 1 / (2 s^2) overflows gives a set that is empty in floating point, even
        // at its mean.
        if !exponent_scale.iter().all(|k| k.is_finite()) {
            return Err(invalid(format!(
                "gaussian sigma {sigma:?} is too small to evaluate; expected sigma above 1e-150"
            )));
        }
        Ok(Self::Gaussian { mean, sigma, lower_height, exponent_scale })
    }

    /// A type-1 Gaussian `N(mean, sigma)`.
    pub fn gaussian_t1(mean: f64, sigma: f64) -> Result<Self, BuildError> {
        Self::gaussian([mean; 2], [sigma; 2], 1.0)
    }

    /// A trapezoidal IT2 MF. The LMF (scaled by `lower_height`) must lie under the UMF everywhere.
    pub fn trapezoid(upper: [f64; 4], lower: [f64; 4], lower_height: f64) -> Result<Self, BuildError> {
        check_corners("upper", upper)?;
        check_corners("lower", lower)?;
        check_height(lower_height)?;
        let mf = Self::Trapezoid { upper, lower, lower_height };
        // Both MFs are piecewise linear: LMF <= UMF everywhere iff it holds at every corner of both.
        for &x in upper.iter().chain(lower.iter()) {
            let g = mf.eval(x);
            let lmf_left = lower_height * trapezoid(x, lower);
            if lmf_left > g.hi + 1e-12 {
                return Err(invalid(format!(
                    "lower MF {lower:?} (height {lower_height}) rises above upper MF {upper:?} at x = {x}"
                )));
            }
        }
        Ok(mf)
    }

    /// A triangular IT2 MF: upper `(a, b, c)`, lower `(a', b', c')`, lower height `h`.
    pub fn triangle(upper: [f64; 3], lower: [f64; 3], lower_height: f64) -> Result<Self, BuildError> {
        let [a, b, c] = upper;
        let [la, lb, lc] = lower;
        Self::trapezoid([a, b, b, c], [la, lb, lb, lc], lower_height)
    }

    /// Membership interval `[LMF(x), UMF(x)]`.
    #[inline(always)]
    pub fn eval(&self, x: f64) -> Interval {
        match *self {
            Self::Gaussian { mean: [m1, m2], lower_height, exponent_scale: [k1, k2], .. } => {
                // UMF: the nearer mean's Gaussian, 1 between the means.
                let near = x.max(m1).min(m2);
                let upper = gauss(x, near, k2);
                // LMF: min(N(m1), N(m2)) is the Gaussian of the mean farther from x.
                let far = if x <= 0.5 * (m1 + m2) { m2 } else { m1 };
                Interval::new(lower_height * gauss(x, far, k1), upper)
            }
            Self::Trapezoid { upper, lower, lower_height, .. } => {
                let hi = trapezoid(x, upper);
                Interval::new((lower_height * trapezoid(x, lower)).min(hi), hi)
            }
        }
    }

    /// The point where the UMF peaks (midpoint of its plateau): the consequent's position in
    /// height type reduction.
    pub fn peak(&self) -> f64 {
        match *self {
            Self::Gaussian { mean: [m1, m2], .. } => 0.5 * (m1 + m2),
            Self::Trapezoid { upper: [_, b, c, _], .. } => 0.5 * (b + c),
        }
    }

    /// True when the FOU is empty, i.e. this is a type-1 set.
    pub fn is_type1(&self) -> bool {
        match *self {
            Self::Gaussian { mean, sigma, lower_height, .. } => {
                mean[0] == mean[1] && sigma[0] == sigma[1] && lower_height == 1.0
            }
            Self::Trapezoid { upper, lower, lower_height, .. } => upper == lower && lower_height == 1.0,
        }
    }

    /// This MF with its FOU removed: the type-1 set of the UMF's principal shape
    /// (Gaussian: mean at the middle of `[m1, m2]`, sigma the mean of `[s1, s2]`; trapezoid: the UMF).
    pub fn without_fou(&self) -> Self {
        match *self {
            Self::Gaussian { mean, sigma, .. } => {
                let (m, s) = (0.5 * (mean[0] + mean[1]), 0.5 * (sigma[0] + sigma[1]));
                Self::Gaussian { mean: [m; 2], sigma: [s; 2], lower_height: 1.0, exponent_scale: [-0.5 / (s * s); 2] }
            }
            Self::Trapezoid { upper, .. } => Self::Trapezoid { upper, lower: upper, lower_height: 1.0 },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uncertain_mean_gaussian_matches_mendel_definition() {
        let mf = Mf::gaussian([4.5, 5.5], [1.0, 1.0], 1.0).unwrap();
        let n = |x: f64, m: f64| (-0.5 * (x - m) * (x - m)).exp();
        for i in 0..=100 {
            let x = i as f64 * 0.1;
            let g = mf.eval(x);
            let upper = if x < 4.5 {
                n(x, 4.5)
            } else if x > 5.5 {
                n(x, 5.5)
            } else {
                1.0
            };
            assert!((g.hi - upper).abs() <= 4.0 * f64::EPSILON * upper, "UMF at {x}");
            assert!((g.lo - n(x, 4.5).min(n(x, 5.5))).abs() < 1e-15, "LMF at {x}");
        }
    }

    #[test]
    fn uncertain_std_gaussian() {
        let mf = Mf::gaussian([5.0, 5.0], [0.5, 1.5], 1.0).unwrap();
        let g = mf.eval(6.0);
        assert!((g.hi - (-0.5f64 / 2.25).exp()).abs() < 1e-15);
        assert!((g.lo - (-2.0f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn triangle_and_trapezoid_shapes() {
        let t = Mf::triangle([-1.0, 0.0, 1.0], [-0.5, 0.0, 0.5], 0.8).unwrap();
        assert_eq!(t.eval(0.0), Interval::new(0.8, 1.0));
        assert_eq!(t.eval(0.5), Interval::new(0.0, 0.5));
        assert_eq!(t.eval(-0.25), Interval::new(0.4, 0.75));
        assert_eq!(t.eval(2.0), Interval::ZERO);
        let shoulder = Mf::trapezoid([-1.0, -1.0, -0.5, 0.0], [-1.0, -1.0, -0.5, 0.0], 1.0).unwrap();
        assert_eq!(shoulder.eval(-1.0).hi, 1.0);
        assert_eq!(shoulder.eval(-0.25).hi, 0.5);
    }

    #[test]
    fn lower_above_upper_is_rejected() {
        let err = Mf::triangle([0.0, 0.5, 1.0], [0.4, 0.9, 0.95], 1.0).unwrap_err();
        assert!(err.to_string().contains("rises above"), "{err}");
        assert!(Mf::gaussian([1.0, 0.0], [1.0, 1.0], 1.0).is_err());
        assert!(Mf::gaussian([0.0, 0.0], [0.0, 1.0], 1.0).is_err());
        assert!(Mf::gaussian([0.0, 0.0], [1.0, 1.0], 1.5).is_err());
        let empty = Mf::gaussian([0.0, 0.0], [1e-200, 1e-200], 1.0).unwrap_err();
        assert!(empty.to_string().contains("too small to evaluate"), "{empty}");
        assert_eq!(Mf::gaussian_t1(0.0, 1e-150).unwrap().eval(0.0).hi, 1.0);
    }

    #[test]
    fn type1_is_zero_fou() {
        let t1 = Mf::gaussian_t1(0.2, 0.3).unwrap();
        assert!(t1.is_type1());
        let g = t1.eval(0.5);
        assert_eq!(g.lo, g.hi);
        assert!(Mf::gaussian([0.1, 0.3], [0.3, 0.3], 1.0).unwrap().without_fou().is_type1());
    }
}
