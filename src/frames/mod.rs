//! dq quantities and the frame transforms that the plant and the controllers share: space
//! vectors `x = (2/3) (x_a + a x_b + a^2 x_c)` (amplitude invariant, so `P = 1.5 Re(v i*)`,
//! THESIS.md eq 3.13), Clarke (abc -> alpha beta) and Park (alpha beta -> a frame at angle
//! theta) and back. Below both `plant` and `control`: neither imports the other for them.

pub mod trig;

/// A space vector `d + j q` (num-complex's `Complex64`).
pub type Cplx = num_complex::Complex64;

/// A pair of d- and q-axis quantities (per unit): a controller's errors and commands.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dq {
    /// d-axis value.
    pub d: f64,
    /// q-axis value.
    pub q: f64,
}

/// `e^{j phi}`.
#[inline]
pub fn expj(phi: f64) -> Cplx {
    let (s, c) = trig::sin_cos(phi);
    Cplx::new(c, s)
}

/// abc -> stationary space vector `alpha + j beta` (amplitude invariant).
pub fn alpha_beta(x: [f64; 3]) -> Cplx {
    const FRAC_1_SQRT_3: f64 = 0.5773502691896258;
    Cplx::new((2.0 * x[0] - x[1] - x[2]) * (1.0 / 3.0), (x[1] - x[2]) * FRAC_1_SQRT_3)
}

/// Stationary space vector -> abc.
pub fn abc_of(s: Cplx) -> [f64; 3] {
    let h = 0.5 * 3.0f64.sqrt();
    [s.re, -0.5 * s.re + h * s.im, -0.5 * s.re - h * s.im]
}

/// abc -> space vector in the frame at angle `theta`.
pub fn abc_to_dq(x: [f64; 3], theta: f64) -> Cplx {
    alpha_beta(x) * expj(-theta)
}

/// Space vector in the frame at angle `theta` -> abc.
pub fn dq_to_abc(x: Cplx, theta: f64) -> [f64; 3] {
    abc_of(x * expj(theta))
}
