//! Four-lane values for the kernels the compiler vectorizes: a bus's three phases with a fourth
//! lane of zero, and a 3x3 matrix kept as its three columns of such lanes. A product is then
//! three broadcast-multiply-adds of whole columns, each row summed in the scalar order
//! `(m0 x0 + m1 x1) + m2 x2`: a vector loop gives the portable loop's bits (no FMA).

/// A bus's three values and a zero lane.
pub type Lanes = [f64; 4];

/// A 3x3 matrix as its columns (the fourth row zero).
pub type Cols = [Lanes; 3];

/// A bus's three values (`v.len() == 3`) and the zero lane.
#[inline(always)]
pub fn of_bus(v: &[f64]) -> Lanes {
    [v[0], v[1], v[2], 0.0]
}

/// `m x`, each row summed as `(m0 x0 + m1 x1) + m2 x2`.
#[inline(always)]
pub fn mul(m: &Cols, x: &Lanes) -> Lanes {
    let mut y = [0.0; 4];
    for r in 0..4 {
        y[r] = m[0][r] * x[0] + m[1][r] * x[1] + m[2][r] * x[2];
    }
    y
}

/// `a + b`, lane by lane.
#[inline(always)]
pub fn add(a: Lanes, b: Lanes) -> Lanes {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
}

/// `a - b`, lane by lane.
#[inline(always)]
pub fn sub(a: Lanes, b: Lanes) -> Lanes {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
}

/// A row-major 3x3 matrix as columns.
pub fn cols(m: &[f64; 9]) -> Cols {
    std::array::from_fn(|c| [m[c], m[3 + c], m[6 + c], 0.0])
}
