//! A closed interval of membership grades or of output values.

/// A closed interval `[lo, hi]`, `lo <= hi`: the membership grade of an interval type-2 set at
/// one point (LMF, UMF), a rule's firing interval, or a type-reduced output `[yl, yr]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Interval {
    /// Lower end (lower MF grade, lower firing strength, or `yl`).
    pub lo: f64,
    /// Upper end (upper MF grade, upper firing strength, or `yr`).
    pub hi: f64,
}

/// `min(a, b)` for NaN-free operands (grades: the evaluation rejects NaN inputs) as one compare
/// and select, without `f64::min`'s NaN handling.
#[inline(always)]
pub(crate) fn min(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// `max(a, b)` for NaN-free operands, as [`min`].
#[inline(always)]
pub(crate) fn max(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

impl Interval {
    /// `[lo, hi]`; the caller guarantees `lo <= hi`.
    pub const fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    /// The degenerate interval `[x, x]` (a type-1 grade).
    pub const fn point(x: f64) -> Self {
        Self { lo: x, hi: x }
    }

    /// The zero interval `[0, 0]`.
    pub const ZERO: Self = Self { lo: 0.0, hi: 0.0 };

    /// IT2 meet with the minimum t-norm (THESIS.md eq 2.22): `[min(lo), min(hi)]`.
    /// Operands are NaN-free grades.
    #[inline(always)]
    pub fn meet_min(self, other: Self) -> Self {
        Self::new(min(self.lo, other.lo), min(self.hi, other.hi))
    }

    /// IT2 meet with the product t-norm: `[lo * lo', hi * hi']`.
    pub fn meet_product(self, other: Self) -> Self {
        Self::new(self.lo * other.lo, self.hi * other.hi)
    }

    /// IT2 join with the maximum s-norm (THESIS.md eq 2.21): `[max(lo), max(hi)]`.
    /// Operands are NaN-free grades.
    #[inline(always)]
    pub fn join_max(self, other: Self) -> Self {
        Self::new(max(self.lo, other.lo), max(self.hi, other.hi))
    }

    /// Sum of both ends (aggregation in center-of-sets and height type reduction).
    pub fn sum(self, other: Self) -> Self {
        Self::new(self.lo + other.lo, self.hi + other.hi)
    }

    /// Both ends scaled by `k >= 0` (a rule weight).
    pub fn scale(self, k: f64) -> Self {
        Self::new(self.lo * k, self.hi * k)
    }

    /// Width `hi - lo`; zero for a type-1 grade.
    pub fn width(self) -> f64 {
        self.hi - self.lo
    }

    /// Midpoint `(lo + hi) / 2`: the crisp output of a type-reduced set.
    pub fn mid(self) -> f64 {
        (self.lo + self.hi) / 2.0
    }
}
