//! Type reduction of interval weights on sorted positions: `[yl, yr]` of
//! `sum x_i w_i / sum w_i` over all `w_i` in `[lo_i, hi_i]` (REFERENCES.md §1;
//! Mendel 2001 ch. 9; derivation in `docs/models/it2_fls.md`).
//!
//! The exact algorithms (exhaustive, KM, EKM, EIASC) only search for the *switch index* `k`
//! (left end: upper weights on the first `k` points, lower weights on the rest; right end the
//! other way round) and stop when `k` stops changing; all of them then evaluate the end point
//! with the same [`endpoint`] sum, so they agree to the last digit whenever they find the same
//! switch. Nie-Tan and the Wu-Mendel uncertainty bounds are closed-form approximations.
//!
//! Degenerate inputs (one behaviour for every algorithm):
//! - no points, or every upper weight zero (no rule fires): [`reduce`] returns `None`;
//! - every lower weight zero but some upper weight positive: the exact ends are the limits of the
//!   formula (e.g. `yl` = the leftmost position with a positive upper weight); Wu-Mendel, whose
//!   bounds divide by `sum lo`, falls back to EKM;
//! - a single point: `[x, x]`.

use super::Interval;

/// Type-reduction algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Algorithm {
    /// Exhaustive switch search, every switch index with fresh sums, O(N^2): the test oracle (exact).
    Exhaustive,
    /// Karnik-Mendel (2001), exact.
    Km,
    /// Enhanced Karnik-Mendel (Wu and Mendel 2009): better start, incremental sums; exact.
    Ekm,
    /// Enhanced iterative algorithm with stop condition (Wu and Nie 2011); exact.
    Eiasc,
    /// Nie-Tan closed form `sum x (lo + hi) / sum (lo + hi)` (approximate; `yl = yr`).
    NieTan,
    /// Wu-Mendel (2002) uncertainty bounds, the midpoints of the inner and outer bounds (approximate).
    WuMendel,
}

impl Algorithm {
    /// Every algorithm, exact ones first.
    pub const ALL: [Algorithm; 6] = [Self::Exhaustive, Self::Km, Self::Ekm, Self::Eiasc, Self::NieTan, Self::WuMendel];

    /// True for the algorithms that compute `[yl, yr]` exactly.
    pub fn is_exact(self) -> bool {
        !matches!(self, Self::NieTan | Self::WuMendel)
    }

    /// The name used in parameter files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Exhaustive => "exhaustive",
            Self::Km => "km",
            Self::Ekm => "ekm",
            Self::Eiasc => "eiasc",
            Self::NieTan => "nie_tan",
            Self::WuMendel => "wu_mendel",
        }
    }

    /// Parse a parameter-file name (see [`Algorithm::name`]).
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.name() == s)
    }
}

/// Positions sorted ascending with their weight intervals `[lo_i, hi_i]`, `0 <= lo_i <= hi_i`.
#[derive(Debug, Clone, Copy)]
pub struct Points<'a> {
    /// Positions, ascending.
    pub x: &'a [f64],
    /// Lower weights.
    pub lo: &'a [f64],
    /// Upper weights.
    pub hi: &'a [f64],
}

impl<'a> Points<'a> {
    /// Bundle three equally long slices.
    ///
    /// # Panics
    /// If the lengths differ (a caller contract violation).
    pub fn new(x: &'a [f64], lo: &'a [f64], hi: &'a [f64]) -> Self {
        assert!(x.len() == lo.len() && x.len() == hi.len(), "Points: slices of unequal length");
        debug_assert!(x.windows(2).all(|w| w[0] <= w[1]), "Points: positions not sorted");
        Self { x, lo, hi }
    }

    fn len(&self) -> usize {
        self.x.len()
    }

    /// The switch index for a trial end point `y`: the points at `y` itself keep their upper
    /// weight (left end: `x <= y` take upper weights; right end: `x < y` take lower weights), so an
    /// end point sitting on a position never switches that position's weight off.
    ///
    /// `y` is first clamped to `span`, the positions of the first and last point with a positive
    /// upper weight, where every end point lies; incremental sums can round an end point just
    /// outside it.
    fn switch(&self, y: f64, end: End, span: [f64; 2]) -> usize {
        let y = y.clamp(span[0], span[1]);
        match end {
            End::Left => self.x.partition_point(|&xi| xi <= y),
            End::Right => self.x.partition_point(|&xi| xi < y),
        }
    }
}

impl Points<'_> {
    /// Positions of the first and last point with a positive upper weight.
    fn span(&self) -> [f64; 2] {
        let first = self.hi.iter().position(|&w| w > 0.0).unwrap_or(0);
        let last = self.hi.iter().rposition(|&w| w > 0.0).unwrap_or(0);
        if self.x.is_empty() {
            [0.0, 0.0]
        } else {
            [self.x[first], self.x[last]]
        }
    }
}

/// Which end of the type-reduced interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// `yl`: upper weights left of the switch, lower weights right of it.
    Left,
    /// `yr`: lower weights left of the switch, upper weights right of it.
    Right,
}

/// `sum x_i w_i / sum w_i` with the embedded weights of switch index `k` for the given end.
/// NaN when that embedding has zero total weight.
#[inline]
pub fn endpoint(p: Points<'_>, k: usize, end: End) -> f64 {
    let n = p.len();
    let (x, lo, hi) = (&p.x[..n], &p.lo[..n], &p.hi[..n]);
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..n {
        let upper = (i < k) == (end == End::Left);
        let w = if upper { hi[i] } else { lo[i] };
        num += x[i] * w;
        den += w;
    }
    num / den
}

/// The exhaustive switch search (the oracle): every switch index evaluated with fresh sums, O(N^2).
fn exhaustive(p: Points<'_>, end: End) -> usize {
    let mut best = (f64::NAN, 0usize);
    for k in 0..=p.len() {
        let y = endpoint(p, k, end);
        let better = match end {
            End::Left => y < best.0 || best.0.is_nan(),
            End::Right => y > best.0 || best.0.is_nan(),
        };
        if !y.is_nan() && better {
            best = (y, k);
        }
    }
    best.1
}

/// Karnik-Mendel iteration from the Nie-Tan start; stops when the switch index repeats.
fn km(p: Points<'_>, end: End) -> usize {
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..p.len() {
        let w = p.lo[i] + p.hi[i];
        num += p.x[i] * w;
        den += w;
    }
    let span = p.span();
    let mut k = p.switch(num / den, end, span);
    for _ in 0..=p.len() {
        let next = p.switch(endpoint(p, k, end), end, span);
        if next == k {
            break;
        }
        k = next;
    }
    k
}

/// Enhanced KM (Wu and Mendel 2009): start at round(N/2.4) (left) or round(N/1.7) (right),
/// update the sums incrementally.
fn ekm(p: Points<'_>, end: End) -> usize {
    let n = p.len();
    let start = match end {
        End::Left => n as f64 / 2.4,
        End::Right => n as f64 / 1.7,
    };
    let mut k = (start.round() as usize).min(n);
    let sums = |k: usize| {
        let (mut a, mut b) = (0.0, 0.0);
        for i in 0..n {
            let upper = (i < k) == (end == End::Left);
            let w = if upper { p.hi[i] } else { p.lo[i] };
            a += p.x[i] * w;
            b += w;
        }
        (a, b)
    };
    let span = p.span();
    let (mut a, mut b) = sums(k);
    if b <= 0.0 {
        // The start embedding carries no weight (all lower weights zero on one side): restart
        // from the all-upper embedding, which does.
        k = match end {
            End::Left => n,
            End::Right => 0,
        };
        (a, b) = sums(k);
    }
    for _ in 0..=n {
        let next = p.switch(a / b, end, span);
        if next == k {
            break;
        }
        let (from, to, sign) = if next > k { (k, next, 1.0) } else { (next, k, -1.0) };
        // Moving the switch right turns lower into upper weights for the left end, and upper
        // into lower for the right end.
        let sign = if end == End::Left { sign } else { -sign };
        for i in from..to {
            let dw = p.hi[i] - p.lo[i];
            a += sign * p.x[i] * dw;
            b += sign * dw;
        }
        k = next;
        if b <= 0.0 {
            (a, b) = sums(k);
        }
    }
    k
}

/// `sum x lo` and `sum lo`: the all-lower embedding EIASC starts from at both ends.
#[inline]
fn all_lower_sums(p: Points<'_>) -> (f64, f64) {
    let n = p.len();
    let (x, lo) = (&p.x[..n], &p.lo[..n]);
    let (mut a, mut b) = (0.0, 0.0);
    for i in 0..n {
        a += x[i] * lo[i];
        b += lo[i];
    }
    (a, b)
}

/// EIASC (Wu and Nie 2011): from the all-lower embedding (its sums `all_lower`), move upper
/// weights in from the outside one point at a time until the next point lies beyond the running
/// end point (compared as `a <= x b`, without dividing).
#[inline]
fn eiasc(p: Points<'_>, end: End, all_lower: (f64, f64)) -> usize {
    let n = p.len();
    let p = Points { x: &p.x[..n], lo: &p.lo[..n], hi: &p.hi[..n] };
    let (mut a, mut b) = all_lower;
    match end {
        End::Left => {
            let mut k = 0;
            while k < n {
                let dw = p.hi[k] - p.lo[k];
                a += p.x[k] * dw;
                b += dw;
                k += 1;
                if k < n && b > 0.0 && a <= p.x[k] * b {
                    break;
                }
            }
            k
        }
        End::Right => {
            let mut k = n;
            while k > 0 {
                k -= 1;
                let dw = p.hi[k] - p.lo[k];
                a += p.x[k] * dw;
                b += dw;
                if k > 0 && b > 0.0 && a >= p.x[k - 1] * b {
                    break;
                }
            }
            k
        }
    }
}

/// The switch index of one end, by an exact algorithm.
#[inline(always)]
fn switch_index(alg: Algorithm, p: Points<'_>, end: End) -> usize {
    match alg {
        Algorithm::Exhaustive => exhaustive(p, end),
        Algorithm::Km => km(p, end),
        Algorithm::Ekm => ekm(p, end),
        Algorithm::Eiasc => eiasc(p, end, all_lower_sums(p)),
        Algorithm::NieTan | Algorithm::WuMendel => panic!("{alg:?} is not an exact algorithm"),
    }
}

/// One exact end point with an exact algorithm.
///
/// # Panics
/// If `alg` is not exact (see [`Algorithm::is_exact`]).
#[inline]
pub fn exact_end(alg: Algorithm, p: Points<'_>, end: End) -> f64 {
    endpoint(p, switch_index(alg, p, end), end)
}

/// Both exact ends. When both ends are on the same points (centroid, height), EIASC's two
/// searches start from one all-lower sum.
#[inline(always)]
fn exact(alg: Algorithm, left: Points<'_>, right: Points<'_>) -> Interval {
    // Both ends carry the same weights (the contract of `reduce`): the same positions mean
    // the same points.
    let same = std::ptr::eq(left.x, right.x);
    let (kl, kr) = match alg {
        Algorithm::Eiasc if same => {
            let start = all_lower_sums(left);
            (eiasc(left, End::Left, start), eiasc(right, End::Right, start))
        }
        _ => (switch_index(alg, left, End::Left), switch_index(alg, right, End::Right)),
    };
    Interval::new(endpoint(left, kl, End::Left), endpoint(right, kr, End::Right))
}

/// Wu-Mendel (2002) uncertainty bounds of `yl` and `yr`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WuMendelBounds {
    /// Lower (outer) bound of `yl`.
    pub yl_outer: f64,
    /// Upper (inner) bound of `yl`: `min(sum lo x / sum lo, sum hi x / sum hi)`.
    pub yl_inner: f64,
    /// Lower (inner) bound of `yr`: `max(sum lo x / sum lo, sum hi x / sum hi)`.
    pub yr_inner: f64,
    /// Upper (outer) bound of `yr`.
    pub yr_outer: f64,
}

impl WuMendelBounds {
    /// The approximate `[yl, yr]`: midpoints of each end's bounds.
    pub fn interval(&self) -> Interval {
        Interval::new(0.5 * (self.yl_outer + self.yl_inner), 0.5 * (self.yr_inner + self.yr_outer))
    }
}

/// The Wu-Mendel bounds; `None` when `sum lo = 0` or `sum hi = 0` (the bounds divide by both).
/// `left` holds the positions for `yl` (consequent left centroids), `right` those for `yr`.
pub fn wu_mendel_bounds(left: Points<'_>, right: Points<'_>) -> Option<WuMendelBounds> {
    let sum = |v: &[f64]| v.iter().sum::<f64>();
    let dot = |x: &[f64], w: &[f64]| x.iter().zip(w).map(|(a, b)| a * b).sum::<f64>();
    let (s_lo, s_hi) = (sum(left.lo), sum(left.hi));
    if !(s_lo > 0.0 && s_hi > 0.0) {
        return None;
    }
    let n = left.len();
    let spread = (s_hi - s_lo) / (s_hi * s_lo);
    // yl: eq. (14)-(15) of Wu and Mendel, IEEE TFS 10(5), 2002.
    let yl0 = dot(left.x, left.lo) / s_lo;
    let ylm = dot(left.x, left.hi) / s_hi;
    let yl_inner = yl0.min(ylm);
    let (x1, xm) = (left.x[0], left.x[n - 1]);
    let a: f64 = (0..n).map(|i| left.lo[i] * (left.x[i] - x1)).sum();
    let b: f64 = (0..n).map(|i| left.hi[i] * (xm - left.x[i])).sum();
    let yl_outer = yl_inner - if a + b > 0.0 { spread * a * b / (a + b) } else { 0.0 };
    // yr: the inner bound is the max of the two averages (two popular libraries use min).
    let yr0 = dot(right.x, right.lo) / s_lo;
    let yrm = dot(right.x, right.hi) / s_hi;
    let yr_inner = yr0.max(yrm);
    let (x1, xm) = (right.x[0], right.x[n - 1]);
    let a: f64 = (0..n).map(|i| right.hi[i] * (right.x[i] - x1)).sum();
    let b: f64 = (0..n).map(|i| right.lo[i] * (xm - right.x[i])).sum();
    let yr_outer = yr_inner + if a + b > 0.0 { spread * a * b / (a + b) } else { 0.0 };
    Some(WuMendelBounds { yl_outer, yl_inner, yr_inner, yr_outer })
}

/// Type-reduce: `[yl, yr]` from `left` (positions for `yl`) and `right` (positions for `yr`),
/// which carry the same weights in their own sort orders; for centroid and height type reduction
/// they are the same points. `None` when no weight is positive (see the module docs).
#[inline]
pub fn reduce(alg: Algorithm, left: Points<'_>, right: Points<'_>) -> Option<Interval> {
    if left.len() == 0 || !left.hi.iter().any(|&w| w > 0.0) {
        return None;
    }
    match alg {
        Algorithm::NieTan => {
            let (mut num, mut den) = (0.0, 0.0);
            for p in [left, right] {
                for i in 0..p.len() {
                    let w = p.lo[i] + p.hi[i];
                    num += p.x[i] * w;
                    den += w;
                }
            }
            Some(Interval::point(num / den))
        }
        Algorithm::WuMendel => match wu_mendel_bounds(left, right) {
            Some(b) => Some(b.interval()),
            None => reduce(Algorithm::Ekm, left, right),
        },
        exact_alg => Some(exact(exact_alg, left, right)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_point_and_no_weight() {
        let p = Points::new(&[0.3], &[0.0], &[0.5]);
        for alg in Algorithm::ALL {
            assert_eq!(reduce(alg, p, p), Some(Interval::point(0.3)), "{alg:?}");
        }
        let z = Points::new(&[0.1, 0.2], &[0.0, 0.0], &[0.0, 0.0]);
        for alg in Algorithm::ALL {
            assert_eq!(reduce(alg, z, z), None, "{alg:?}");
        }
    }

    #[test]
    fn all_lower_zero_gives_the_limits() {
        let p = Points::new(&[-0.5, 0.0, 0.7], &[0.0, 0.0, 0.0], &[0.0, 1.0, 0.5]);
        for alg in [Algorithm::Exhaustive, Algorithm::Km, Algorithm::Ekm, Algorithm::Eiasc, Algorithm::WuMendel] {
            let y = reduce(alg, p, p).unwrap();
            assert_eq!(y, Interval::new(0.0, 0.7), "{alg:?}");
        }
    }

    #[test]
    fn names_round_trip() {
        for alg in Algorithm::ALL {
            assert_eq!(Algorithm::from_name(alg.name()), Some(alg));
        }
    }
}
