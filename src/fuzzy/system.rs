//! A fuzzy logic system: variables, rules, inference and type reduction, evaluated without
//! allocating into a caller-owned [`Workspace`].

use super::interval::{max, min};
use super::reduction::{self, Algorithm, Points};
use super::{BuildError, EvalError, Interval, Mf};

/// A linguistic variable: a name, its universe of discourse and its terms.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Variable name (`e`, `de`, `u` ...).
    pub name: String,
    /// Universe of discourse `[min, max]`.
    pub range: [f64; 2],
    /// Terms in order: name and membership function.
    pub terms: Vec<(String, Mf)>,
}

impl Variable {
    /// A variable from its terms.
    pub fn new<S: Into<String>>(name: impl Into<String>, range: [f64; 2], terms: Vec<(S, Mf)>) -> Self {
        Self { name: name.into(), range, terms: terms.into_iter().map(|(n, mf)| (n.into(), mf)).collect() }
    }

    /// Index of the term called `name`.
    pub fn term_index(&self, name: &str) -> Option<usize> {
        self.terms.iter().position(|(n, _)| n == name)
    }

    fn term_list(&self) -> String {
        self.terms.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", ")
    }

    /// True when every term is a type-1 set.
    pub fn is_type1(&self) -> bool {
        self.terms.iter().all(|(_, mf)| mf.is_type1())
    }
}

/// The t-norm used for rule antecedents (meet) and, in centroid type reduction, for implication.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TNorm {
    /// Minimum (the thesis's choice).
    Min,
    /// Algebraic product.
    Product,
}

/// How the fired rule consequents become `[yl, yr]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TypeReduction {
    /// Centroid of the aggregated (max-joined) output IT2 set sampled on the output domain grid.
    Centroid,
    /// Center of sets: each consequent's own centroid interval, weighted by the firing intervals.
    CenterOfSets,
    /// Height: each consequent contributes the point where its UMF peaks.
    Height,
}

/// One rule: a term index per input, the consequent term index and a weight in `[0, 1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    /// Antecedent term index per input.
    pub antecedents: Vec<usize>,
    /// Consequent term index.
    pub consequent: usize,
    /// Rule weight, multiplies the firing interval.
    pub weight: f64,
}

/// Result of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// Crisp output `(yl + yr) / 2`.
    pub y: f64,
    /// Left end of the type-reduced set.
    pub yl: f64,
    /// Right end of the type-reduced set.
    pub yr: f64,
    /// False when no rule fired; the output is then the centre of the output universe.
    pub fired: bool,
}

/// Builder of a [`Fls`]; validation happens in [`FlsBuilder::build`].
#[derive(Debug, Clone)]
#[must_use]
pub struct FlsBuilder {
    inputs: Vec<Variable>,
    output: Variable,
    rules: Vec<(Vec<String>, String, f64)>,
    t_norm: TNorm,
    reduction: TypeReduction,
    algorithm: Algorithm,
    domain_points: usize,
}

impl FlsBuilder {
    /// A system with these inputs and output and no rules. Defaults: min t-norm, center-of-sets
    /// type reduction with KM, a 101-point output domain grid.
    pub fn new(inputs: Vec<Variable>, output: Variable) -> Self {
        Self {
            inputs,
            output,
            rules: Vec::new(),
            t_norm: TNorm::Min,
            reduction: TypeReduction::CenterOfSets,
            algorithm: Algorithm::Km,
            domain_points: 101,
        }
    }

    /// Add a rule by term names: one antecedent per input, the consequent, a weight.
    pub fn rule(mut self, antecedents: &[&str], consequent: &str, weight: f64) -> Self {
        self.rules.push((antecedents.iter().map(|s| s.to_string()).collect(), consequent.to_string(), weight));
        self
    }

    /// The t-norm for antecedents and (centroid type reduction) implication.
    pub fn t_norm(mut self, t: TNorm) -> Self {
        self.t_norm = t;
        self
    }

    /// The type-reduction method.
    pub fn type_reduction(mut self, r: TypeReduction) -> Self {
        self.reduction = r;
        self
    }

    /// The type-reduction algorithm.
    pub fn algorithm(mut self, a: Algorithm) -> Self {
        self.algorithm = a;
        self
    }

    /// Points of the output domain grid (centroid type reduction; centroids of the consequents
    /// for center-of-sets).
    pub fn domain_points(mut self, n: usize) -> Self {
        self.domain_points = n;
        self
    }

    /// Validate and precompute everything evaluation needs.
    pub fn build(self) -> Result<Fls, BuildError> {
        if self.inputs.is_empty() {
            return Err(BuildError::Empty("a fuzzy system needs at least one input".into()));
        }
        for v in self.inputs.iter().chain(std::iter::once(&self.output)) {
            if v.terms.is_empty() {
                return Err(BuildError::Empty(format!("variable `{}` has no terms", v.name)));
            }
            let [min, max] = v.range;
            if !(min.is_finite() && max.is_finite() && min < max) {
                return Err(BuildError::Range { variable: v.name.clone(), min, max });
            }
        }
        if self.rules.is_empty() {
            return Err(BuildError::Empty("the rule base is empty".into()));
        }
        if self.domain_points < 2 {
            return Err(BuildError::Grid(self.domain_points));
        }
        let lookup = |rule: usize, var: &Variable, term: &str| {
            var.term_index(term).ok_or_else(|| BuildError::UnknownTerm {
                rule,
                variable: var.name.clone(),
                term: term.to_string(),
                known: var.term_list(),
            })
        };
        let mut rules = Vec::with_capacity(self.rules.len());
        for (r, (ante, cons, weight)) in self.rules.iter().enumerate() {
            if ante.len() != self.inputs.len() {
                return Err(BuildError::Arity { rule: r, got: ante.len(), expected: self.inputs.len() });
            }
            if !(0.0..=1.0).contains(weight) {
                return Err(BuildError::Weight { rule: r, weight: *weight });
            }
            let antecedents =
                ante.iter().zip(&self.inputs).map(|(t, v)| lookup(r, v, t)).collect::<Result<Vec<_>, _>>()?;
            rules.push(Rule { antecedents, consequent: lookup(r, &self.output, cons)?, weight: *weight });
        }
        Fls::new(self.inputs, self.output, rules, self.t_norm, self.reduction, self.algorithm, self.domain_points)
    }
}

/// Every input term's Gaussian parameters as structure-of-arrays, when all input terms are
/// Gaussian: the fuzzification then runs as straight loops that the compiler vectorizes.
#[derive(Debug, Clone)]
struct GaussianBank {
    input: Vec<usize>,
    m1: Vec<f64>,
    m2: Vec<f64>,
    mid: Vec<f64>,
    k_lower: Vec<f64>,
    k_upper: Vec<f64>,
    lower_height: Vec<f64>,
    /// Every lower height is 1 (the multiplication is skipped).
    unit_heights: bool,
    /// The CPU has AVX2 (x86-64): fuzzify four lanes at a time.
    avx2: bool,
}

impl GaussianBank {
    fn of(inputs: &[Variable]) -> Option<Self> {
        let mut b = Self {
            input: vec![],
            m1: vec![],
            m2: vec![],
            mid: vec![],
            k_lower: vec![],
            k_upper: vec![],
            lower_height: vec![],
            unit_heights: false,
            avx2: false,
        };
        for (i, v) in inputs.iter().enumerate() {
            for (_, mf) in &v.terms {
                let Mf::Gaussian { mean, lower_height, exponent_scale, .. } = *mf else { return None };
                b.input.push(i);
                b.m1.push(mean[0]);
                b.m2.push(mean[1]);
                b.mid.push(0.5 * (mean[0] + mean[1]));
                b.k_lower.push(exponent_scale[0]);
                b.k_upper.push(exponent_scale[1]);
                b.lower_height.push(lower_height);
            }
        }
        b.unit_heights = b.lower_height.iter().all(|&h| h == 1.0);
        #[cfg(target_arch = "x86_64")]
        {
            b.avx2 = std::arch::is_x86_feature_detected!("avx2");
        }
        Some(b)
    }

    /// The grades of every term at the inputs `x`, the same arithmetic as [`Mf::eval`]. On a CPU
    /// with AVX2 the same loops run four lanes wide (no FMA: the same roundings, bit for bit).
    fn fuzzify(&self, x: &[f64], ws: &mut Workspace) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only when the CPU reported AVX2 (`GaussianBank::of`).
            unsafe { self.fuzzify_avx2(x, ws) };
            return;
        }
        self.fuzzify_lanes(x, ws)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn fuzzify_avx2(&self, x: &[f64], ws: &mut Workspace) {
        self.fuzzify_lanes(x, ws)
    }

    #[inline(always)]
    fn fuzzify_lanes(&self, x: &[f64], ws: &mut Workspace) {
        let n = self.m1.len();
        let (a_lo, a_hi) = ws.mu.split_at_mut(n);
        let (a_lo, a_hi) = (&mut a_lo[..n], &mut a_hi[..n]);
        let (input, m1, m2, mid) = (&self.input[..n], &self.m1[..n], &self.m2[..n], &self.mid[..n]);
        let (k_lower, k_upper) = (&self.k_lower[..n], &self.k_upper[..n]);
        for j in 0..n {
            let xj = x[input[j]];
            // x is finite (checked by `eval`): plain compares instead of f64::max/min.
            let du = xj - min(max(xj, m1[j]), m2[j]);
            a_hi[j] = k_upper[j] * du * du;
            let far = if xj <= mid[j] { m2[j] } else { m1[j] };
            let dl = xj - far;
            a_lo[j] = k_lower[j] * dl * dl;
        }
        exp_in_place(&mut ws.mu[..2 * n]);
        let a_lo = &mut ws.mu[..n];
        if !self.unit_heights {
            for (lo, h) in a_lo.iter_mut().zip(&self.lower_height) {
                *lo *= h;
            }
        }
    }
}

/// `e^a` of every element (all `<= 0`): one straight loop.
fn exp_in_place(a: &mut [f64]) {
    for x in a {
        *x = super::exp::exp_nonpositive(*x);
    }
}

/// An evaluated-in-place fuzzy logic system (type-1 or interval type-2).
#[derive(Debug, Clone)]
pub struct Fls {
    inputs: Vec<Variable>,
    output: Variable,
    rules: Vec<Rule>,
    t_norm: TNorm,
    reduction: TypeReduction,
    algorithm: Algorithm,
    /// Offset of each input's first term in the flat membership array.
    term_offset: Vec<usize>,
    /// All input terms as Gaussian arrays, when they all are.
    gaussians: Option<GaussianBank>,
    /// Flat membership indices of the antecedents, `n_inputs` per rule.
    antecedents: Vec<usize>,
    /// Consequent term index of every rule, in rule order (centroid type reduction).
    consequent_of: Vec<usize>,
    /// Center of sets and height: the rules of each slot of the left-end order (a consequent),
    /// ascending, slot after slot, as the flat grade indices of their antecedents (`n_inputs`
    /// per rule); slot `s` holds rules `slot_start[s]..slot_start[s + 1]` of that order. Each
    /// slot's firing sum is formed in one pass, every rule fired as it is added (in rule order:
    /// the same sums as adding every rule's firing interval to a zero), straight into the order
    /// type reduction reads; the firing intervals themselves are not stored.
    slot_antecedents: Vec<usize>,
    slot_start: Vec<usize>,
    /// The rule weights in the slots' order; `None` when all are 1.
    slot_weights: Option<Vec<f64>>,
    /// For each slot of the right-end order, the left-end slot of the same consequent.
    right_from_left: Vec<usize>,
    /// Number of second-input terms when the rules are the full two-input table, row-major.
    table: Option<usize>,
    /// Weight of every rule; `None` when all are 1 (the multiplication is skipped).
    weights: Option<Vec<f64>>,
    /// Output domain grid.
    grid: Vec<f64>,
    /// The consequent terms that are not zero at each grid point, with their grades, point after
    /// point: point `j` has `grid_grades[grid_start[j]..grid_start[j + 1]]`, terms ascending. A
    /// term that is zero there adds nothing to the max-join (its meet with a firing strength is
    /// zero), so the aggregation skips it: a triangular set covers a few points of the grid.
    grid_grades: Vec<(usize, Interval)>,
    grid_start: Vec<usize>,
    /// Centroid interval of every consequent term.
    centroids: Vec<Interval>,
    /// The positions of the left end, ascending (consequent centroids' left ends, or peaks).
    left_x: Vec<f64>,
    /// True when both ends use one order (height; center of sets with monotone centroids).
    same_order: bool,
    /// True when both ends use the same positions too (height).
    same_points: bool,
    /// The positions of the right end, in its own order (see `right_from_left`).
    right_x: Vec<f64>,
}

/// The two halves of the grade array: lower grades, upper grades.
fn halves(mu: &[f64]) -> (&[f64], &[f64]) {
    mu.split_at(mu.len() / 2)
}

/// Scratch memory of one evaluation, made by [`Fls::workspace`].
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Every term's lower grade, then every term's upper grade.
    mu: Vec<f64>,
    /// Every term's grades as a pair `[lower, upper]`, what the slot sums read.
    pairs: Vec<[f64; 2]>,
    firing: Vec<Interval>,
    consequents: Vec<Interval>,
    lo_l: Vec<f64>,
    hi_l: Vec<f64>,
    lo_r: Vec<f64>,
    hi_r: Vec<f64>,
}

impl Workspace {
    /// Lower and upper grades of every term.
    fn grades(&self) -> (&[f64], &[f64]) {
        halves(&self.mu)
    }

    /// Membership intervals of the last evaluation, input by input, term by term.
    pub fn memberships(&self) -> impl Iterator<Item = Interval> + '_ {
        let (lo, hi) = self.grades();
        lo.iter().zip(hi).map(|(&lo, &hi)| Interval::new(lo, hi))
    }
}

/// Centroid `[cl, cr]` of one IT2 set sampled at `grid` (ascending), by `alg`.
/// Returns `None` when the set is zero on the whole grid.
pub fn centroid(mf: &Mf, grid: &[f64], alg: Algorithm) -> Option<Interval> {
    let grades: Vec<Interval> = grid.iter().map(|&x| mf.eval(x)).collect();
    let lo: Vec<f64> = grades.iter().map(|g| g.lo).collect();
    let hi: Vec<f64> = grades.iter().map(|g| g.hi).collect();
    let p = Points::new(grid, &lo, &hi);
    reduction::reduce(alg, p, p)
}

/// Firing intervals: the t-norm `meet` over each rule's antecedent grades. `table` is the
/// number of second-input terms when the rules are the full two-input table in row-major order
/// (the controllers' case: no index lookups).
#[inline(always)]
fn fire(
    firing: &mut [Interval],
    ante: &[usize],
    n_in: usize,
    table: Option<usize>,
    (lo, hi): (&[f64], &[f64]),
    meet: impl Fn(Interval, Interval) -> Interval,
) {
    // Grades are kept as two arrays (written by 8-byte stores, read by 8-byte loads: an interval
    // array written lane by lane and read 16 bytes at a time stalls store forwarding).
    let mu = |k: usize| Interval::new(lo[k], hi[k]);
    if let Some(cols) = table {
        let rows = lo.len() - cols;
        let (row_lo, col_lo) = lo.split_at(rows);
        let (row_hi, col_hi) = hi.split_at(rows);
        for ((row, &a_lo), &a_hi) in firing.chunks_exact_mut(cols).zip(row_lo).zip(row_hi) {
            let a = Interval::new(a_lo, a_hi);
            for ((f, &b_lo), &b_hi) in row.iter_mut().zip(col_lo).zip(col_hi) {
                *f = meet(a, Interval::new(b_lo, b_hi));
            }
        }
    } else if n_in == 2 {
        for (f, a) in firing.iter_mut().zip(ante.chunks_exact(2)) {
            *f = meet(mu(a[0]), mu(a[1]));
        }
    } else {
        for (f, a) in firing.iter_mut().zip(ante.chunks_exact(n_in)) {
            *f = a[1..].iter().fold(mu(a[0]), |acc, &m| meet(acc, mu(m)));
        }
    }
}

/// Per-consequent max-join of the firing intervals (centroid type reduction): one pass in rule
/// order. (Folding rule groups one consequent at a time costs a mispredicted loop exit per
/// group, more than the whole join.)
fn join_per_consequent(out: &mut [Interval], firing: &[Interval], consequent_of: &[usize]) {
    out.fill(Interval::ZERO);
    for (f, &c) in firing.iter().zip(consequent_of) {
        out[c] = out[c].join_max(*f);
    }
}

/// The t-norms on `[lower, upper]` pairs, as [`Interval::meet_min`] and
/// [`Interval::meet_product`] compute them.
fn meet_min(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [min(a[0], b[0]), min(a[1], b[1])]
}

fn meet_product(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] * b[0], a[1] * b[1]]
}

/// Center of sets and height: each slot's firing sum `(lo[s], hi[s])`, every rule fired (the
/// t-norm `meet` over its `n_in` antecedents' grade pairs, times its weight) as it is added.
/// One pass, no firing array: the same arithmetic in the same order as firing every rule and
/// then summing each slot's, so the same bits. The lower and upper ends are one pair, what a
/// two-lane vector register holds.
#[inline(always)]
fn slot_sums(
    (lo, hi): (&mut [f64], &mut [f64]),
    (slot_start, antecedents, grades): (&[usize], &[usize], &[[f64; 2]]),
    n_in: usize,
    weights: Option<&[f64]>,
    meet: impl Fn([f64; 2], [f64; 2]) -> [f64; 2],
) {
    debug_assert!(antecedents.iter().all(|&k| k < grades.len()));
    // SAFETY: every antecedent index is below `grades.len()`: they index the system's own terms
    // (built by `Fls::new`), and `eval` checked that the workspace is this system's.
    let grade = |k: usize| unsafe { *grades.get_unchecked(k) };
    for ((lo, hi), bounds) in lo.iter_mut().zip(hi.iter_mut()).zip(slot_start.windows(2)) {
        let mut sum = [0.0; 2];
        let rules = antecedents[bounds[0] * n_in..bounds[1] * n_in].chunks_exact(n_in);
        for (r, a) in (bounds[0]..).zip(rules) {
            let mut f = a[1..].iter().fold(grade(a[0]), |f, &k| meet(f, grade(k)));
            if let Some(w) = weights {
                f = [f[0] * w[r], f[1] * w[r]];
            }
            sum = [sum[0] + f[0], sum[1] + f[1]];
        }
        (*lo, *hi) = (sum[0], sum[1]);
    }
}

fn sorted_order(keys: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..keys.len()).collect();
    order.sort_by(|&a, &b| keys[a].total_cmp(&keys[b]));
    order
}

impl Fls {
    fn new(
        inputs: Vec<Variable>,
        output: Variable,
        rules: Vec<Rule>,
        t_norm: TNorm,
        reduction: TypeReduction,
        algorithm: Algorithm,
        domain_points: usize,
    ) -> Result<Self, BuildError> {
        let gaussians = GaussianBank::of(&inputs);
        let mut term_offset = Vec::with_capacity(inputs.len());
        let mut n = 0;
        for v in &inputs {
            term_offset.push(n);
            n += v.terms.len();
        }
        let antecedents: Vec<usize> =
            rules.iter().flat_map(|r| r.antecedents.iter().zip(&term_offset).map(|(t, off)| off + t)).collect();
        let table = (inputs.len() == 2).then(|| inputs[1].terms.len()).filter(|&cols| {
            rules.len() == inputs[0].terms.len() * cols
                && rules.iter().enumerate().all(|(r, rule)| rule.antecedents == [r / cols, r % cols])
        });
        let consequent_of = rules.iter().map(|r| r.consequent).collect();
        let weights: Option<Vec<f64>> =
            rules.iter().any(|r| r.weight != 1.0).then(|| rules.iter().map(|r| r.weight).collect());
        let [ymin, ymax] = output.range;
        let step = (ymax - ymin) / (domain_points - 1) as f64;
        let grid: Vec<f64> =
            (0..domain_points).map(|j| if j + 1 == domain_points { ymax } else { ymin + step * j as f64 }).collect();
        let (mut grid_grades, mut grid_start) = (Vec::new(), vec![0]);
        for &y in &grid {
            let grades = output.terms.iter().map(|(_, mf)| mf.eval(y)).enumerate();
            grid_grades.extend(grades.filter(|(_, g)| g.hi > 0.0));
            grid_start.push(grid_grades.len());
        }
        let centroids = output
            .terms
            .iter()
            .map(|(name, mf)| {
                centroid(mf, &grid, Algorithm::Exhaustive).ok_or_else(|| BuildError::InvalidMf {
                    what: format!("output term `{name}` is zero on the whole output range [{ymin}, {ymax}]"),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let (left_keys, right_keys): (Vec<f64>, Vec<f64>) = match reduction {
            TypeReduction::Height => output.terms.iter().map(|(_, mf)| (mf.peak(), mf.peak())).unzip(),
            _ => centroids.iter().map(|c| (c.lo, c.hi)).unzip(),
        };
        let left_order = sorted_order(&left_keys);
        let right_order = sorted_order(&right_keys);
        let slot_of = |order: &[usize], c: usize| order.iter().position(|&o| o == c).unwrap_or(0);
        let slots: Vec<usize> = rules.iter().map(|r| slot_of(&left_order, r.consequent)).collect();
        let mut slot_rules = Vec::with_capacity(rules.len());
        let mut slot_start = vec![0];
        for s in 0..left_order.len() {
            slot_rules.extend((0..rules.len()).filter(|&r| slots[r] == s));
            slot_start.push(slot_rules.len());
        }
        let n_in = inputs.len();
        let slot_antecedents =
            slot_rules.iter().flat_map(|&r| antecedents[r * n_in..(r + 1) * n_in].iter().copied()).collect();
        let slot_weights = weights.as_ref().map(|w: &Vec<f64>| slot_rules.iter().map(|&r| w[r]).collect());
        let right_from_left = right_order.iter().map(|&c| slot_of(&left_order, c)).collect();
        let left_x = left_order.iter().map(|&i| left_keys[i]).collect();
        let right_x = right_order.iter().map(|&i| right_keys[i]).collect();
        Ok(Self {
            inputs,
            output,
            rules,
            t_norm,
            reduction,
            algorithm,
            gaussians,
            term_offset,
            antecedents,
            consequent_of,
            slot_antecedents,
            slot_start,
            slot_weights,
            right_from_left,
            table,
            weights,
            grid,
            grid_grades,
            grid_start,
            centroids,
            same_order: left_order == right_order,
            same_points: left_order == right_order && left_x == right_x,
            left_x,
            right_x,
        })
    }

    /// Number of input terms, over all inputs (the grades an evaluation computes).
    fn term_count(&self) -> usize {
        self.inputs.iter().map(|v| v.terms.len()).sum()
    }

    /// Scratch memory for [`Fls::eval`]; make one per thread and reuse it.
    pub fn workspace(&self) -> Workspace {
        let n_mu = self.term_count();
        let n_points = self.grid.len().max(self.output.terms.len());
        Workspace {
            mu: vec![0.0; 2 * n_mu],
            pairs: vec![[0.0; 2]; n_mu],
            firing: vec![Interval::ZERO; self.rules.len()],
            consequents: vec![Interval::ZERO; self.output.terms.len()],
            lo_l: vec![0.0; n_points],
            hi_l: vec![0.0; n_points],
            lo_r: vec![0.0; n_points],
            hi_r: vec![0.0; n_points],
        }
    }

    /// Evaluate the system at the crisp inputs `x` (one per input). Allocates nothing.
    ///
    /// A non-finite input is an error. When no rule fires (every upper firing strength is zero)
    /// the output is the centre of the output universe with `fired = false`.
    ///
    /// # Panics
    /// If `ws` was made by another system (a caller contract violation).
    pub fn eval(&self, x: &[f64], ws: &mut Workspace) -> Result<Output, EvalError> {
        if x.len() != self.inputs.len() {
            return Err(EvalError::Arity { got: x.len(), expected: self.inputs.len() });
        }
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(EvalError::NonFinite { index, value });
        }
        assert!(
            ws.firing.len() == self.rules.len() && ws.pairs.len() == self.term_count(),
            "workspace of another fuzzy system"
        );
        // 1. Fuzzify.
        if let Some(g) = &self.gaussians {
            g.fuzzify(x, ws);
        } else {
            for ((v, &off), &xi) in self.inputs.iter().zip(&self.term_offset).zip(x) {
                for (t, (_, mf)) in v.terms.iter().enumerate() {
                    let g = mf.eval(xi);
                    let n_mu = ws.mu.len() / 2;
                    ws.mu[off + t] = g.lo;
                    ws.mu[n_mu + off + t] = g.hi;
                }
            }
        }
        // 2. Fire: t-norm of the antecedents, times the rule weight (each operator choice its
        //    own monomorphized loop), and 3. type-reduce. Type reduction aggregates per
        //    consequent: the sum for center of sets and height (formed as the rules fire), the
        //    max-join for the centroid of the output set.
        let reduced = match self.reduction {
            TypeReduction::CenterOfSets | TypeReduction::Height => {
                let nc = self.left_x.len();
                let (lower, upper) = halves(&ws.mu);
                for (p, (&lo, &hi)) in ws.pairs.iter_mut().zip(lower.iter().zip(upper)) {
                    *p = [lo, hi];
                }
                let (n_in, w) = (self.inputs.len(), self.slot_weights.as_deref());
                let sums = (&self.slot_start[..], &self.slot_antecedents[..], &ws.pairs[..]);
                let out = (&mut ws.lo_l[..nc], &mut ws.hi_l[..nc]);
                match (self.t_norm, n_in, w) {
                    (TNorm::Min, 2, None) => slot_sums(out, sums, 2, None, meet_min),
                    (TNorm::Product, 2, None) => slot_sums(out, sums, 2, None, meet_product),
                    (TNorm::Min, _, _) => slot_sums(out, sums, n_in, w, meet_min),
                    (TNorm::Product, _, _) => slot_sums(out, sums, n_in, w, meet_product),
                }
                let left = Points::new(&self.left_x, &ws.lo_l[..nc], &ws.hi_l[..nc]);
                if self.same_points {
                    // Height: both ends on the consequents' peaks.
                    reduction::reduce(self.algorithm, left, left)
                } else if self.same_order {
                    // Center of sets with monotone centroids: one gather.
                    reduction::reduce(self.algorithm, left, Points::new(&self.right_x, left.lo, left.hi))
                } else {
                    for (slot, &from) in self.right_from_left.iter().enumerate() {
                        ws.lo_r[slot] = ws.lo_l[from];
                        ws.hi_r[slot] = ws.hi_l[from];
                    }
                    reduction::reduce(self.algorithm, left, Points::new(&self.right_x, &ws.lo_r[..nc], &ws.hi_r[..nc]))
                }
            }
            TypeReduction::Centroid => {
                self.fire(ws);
                join_per_consequent(&mut ws.consequents, &ws.firing, &self.consequent_of);
                let ng = self.grid.len();
                match self.t_norm {
                    TNorm::Min => self.aggregate(ws, Interval::meet_min),
                    TNorm::Product => self.aggregate(ws, Interval::meet_product),
                }
                let p = Points::new(&self.grid, &ws.lo_l[..ng], &ws.hi_l[..ng]);
                reduction::reduce(self.algorithm, p, p)
            }
        };
        // 4. Defuzzify.
        Ok(match reduced {
            Some(y) => Output { y: y.mid(), yl: y.lo, yr: y.hi, fired: true },
            None => {
                let centre = 0.5 * (self.output.range[0] + self.output.range[1]);
                Output { y: centre, yl: centre, yr: centre, fired: false }
            }
        })
    }

    /// Every rule's firing interval at the grades in `ws`, into `ws.firing`.
    fn fire(&self, ws: &mut Workspace) {
        let (n_in, grades) = (self.inputs.len(), halves(&ws.mu));
        match self.t_norm {
            TNorm::Min => fire(&mut ws.firing, &self.antecedents, n_in, self.table, grades, Interval::meet_min),
            TNorm::Product => fire(&mut ws.firing, &self.antecedents, n_in, self.table, grades, Interval::meet_product),
        }
        if let Some(w) = &self.weights {
            ws.firing.iter_mut().zip(w).for_each(|(f, &w)| *f = f.scale(w));
        }
    }

    /// The firing interval of every rule in the last evaluation with `ws`, in rule order
    /// (formed again from the grades `ws` keeps: center of sets and height do not store them).
    pub fn firing<'w>(&self, ws: &'w mut Workspace) -> &'w [Interval] {
        self.fire(ws);
        &ws.firing
    }

    /// Centroid type reduction's aggregated output set on the grid: at each point the max-join of
    /// every consequent's meet with its firing interval, into `ws.lo_l`, `ws.hi_l`.
    #[inline(always)]
    fn aggregate(&self, ws: &mut Workspace, meet: impl Fn(Interval, Interval) -> Interval) {
        for (j, bounds) in self.grid_start.windows(2).enumerate() {
            let agg = self.grid_grades[bounds[0]..bounds[1]]
                .iter()
                .fold(Interval::ZERO, |agg, &(c, g)| agg.join_max(meet(ws.consequents[c], g)));
            (ws.lo_l[j], ws.hi_l[j]) = (agg.lo, agg.hi);
        }
    }

    /// The input variables.
    pub fn inputs(&self) -> &[Variable] {
        &self.inputs
    }

    /// The output variable.
    pub fn output(&self) -> &Variable {
        &self.output
    }

    /// The rules, in order.
    pub fn rules(&self) -> &[Rule] {
        &self.rules
    }

    /// The t-norm.
    pub fn t_norm(&self) -> TNorm {
        self.t_norm
    }

    /// The type-reduction method.
    pub fn type_reduction(&self) -> TypeReduction {
        self.reduction
    }

    /// The type-reduction algorithm.
    pub fn algorithm(&self) -> Algorithm {
        self.algorithm
    }

    /// Centroid interval of every output term (on the output domain grid).
    pub fn consequent_centroids(&self) -> &[Interval] {
        &self.centroids
    }

    /// True when every input and output term is a type-1 set.
    pub fn is_type1(&self) -> bool {
        self.inputs.iter().all(Variable::is_type1) && self.output.is_type1()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(c: f64, half: f64) -> Mf {
        Mf::triangle([c - half, c, c + half], [c - half, c, c + half], 1.0).unwrap()
    }

    fn gapped(reduction: TypeReduction) -> Fls {
        // Input terms cover only [-1, -0.4] and [0.4, 1]: inputs in between fire no rule.
        FlsBuilder::new(
            vec![Variable::new("x", [-1.0, 1.0], vec![("N", tri(-0.7, 0.3)), ("P", tri(0.7, 0.3))])],
            Variable::new("y", [-1.0, 1.0], vec![("N", tri(-0.5, 0.5)), ("P", tri(0.5, 0.5))]),
        )
        .rule(&["N"], "N", 1.0)
        .rule(&["P"], "P", 1.0)
        .type_reduction(reduction)
        .build()
        .unwrap()
    }

    /// Center of sets whose consequent centroids sort differently at the two ends (a wide-FOU
    /// term inside two narrow ones), with two rules on one consequent: against the vertex
    /// enumeration of the per-consequent weight box.
    #[test]
    fn center_of_sets_with_ends_in_different_orders() {
        let g = |m: f64, s: [f64; 2]| Mf::gaussian([m, m], s, 1.0).unwrap();
        let fls = FlsBuilder::new(
            vec![Variable::new(
                "x",
                [-1.0, 1.0],
                vec![("N", g(-0.6, [0.3, 0.45])), ("Z", g(0.0, [0.3, 0.45])), ("P", g(0.6, [0.3, 0.45]))],
            )],
            Variable::new(
                "y",
                [-1.0, 1.0],
                vec![("A", g(0.0, [0.05, 0.6])), ("B", g(0.1, [0.05, 0.05])), ("C", g(-0.5, [0.05, 0.05]))],
            ),
        )
        .rule(&["N"], "C", 1.0)
        .rule(&["Z"], "A", 1.0)
        .rule(&["P"], "B", 1.0)
        .rule(&["P"], "A", 0.5)
        .type_reduction(TypeReduction::CenterOfSets)
        .algorithm(Algorithm::Eiasc)
        .build()
        .unwrap();
        let c = fls.consequent_centroids().to_vec();
        assert!(c[2].lo < c[0].lo && c[0].lo < c[1].lo && c[1].hi < c[0].hi, "orders differ: {c:?}");
        let mut ws = fls.workspace();
        for k in 0..=40 {
            let x = -1.0 + 0.05 * k as f64;
            let out = fls.eval(&[x], &mut ws).unwrap();
            let f = fls.firing(&mut ws);
            let w = [f[1].sum(f[3]), f[2], f[0]];
            let (mut yl, mut yr) = (f64::INFINITY, f64::NEG_INFINITY);
            for vertex in 0..8 {
                let pick = |i: usize| if vertex >> i & 1 == 1 { w[i].hi } else { w[i].lo };
                let den: f64 = (0..3).map(pick).sum();
                yl = yl.min((0..3).map(|i| c[i].lo * pick(i)).sum::<f64>() / den);
                yr = yr.max((0..3).map(|i| c[i].hi * pick(i)).sum::<f64>() / den);
            }
            assert!((out.yl - yl).abs() < 1e-12 && (out.yr - yr).abs() < 1e-12, "x = {x}: {out:?} vs [{yl}, {yr}]");
        }
    }

    #[test]
    fn no_rule_fires_gives_the_centre_of_the_output_universe() {
        for r in [TypeReduction::Centroid, TypeReduction::CenterOfSets, TypeReduction::Height] {
            let fls = gapped(r);
            let mut ws = fls.workspace();
            let out = fls.eval(&[0.0], &mut ws).unwrap();
            assert_eq!(out, Output { y: 0.0, yl: 0.0, yr: 0.0, fired: false }, "{r:?}");
            assert!(fls.eval(&[0.7], &mut ws).unwrap().fired);
        }
    }

    #[test]
    fn single_rule_gives_its_consequent() {
        let fls = FlsBuilder::new(
            vec![Variable::new("x", [-1.0, 1.0], vec![("A", tri(0.0, 1.0))])],
            Variable::new("y", [-1.0, 1.0], vec![("B", Mf::gaussian([0.2, 0.4], [0.1, 0.1], 1.0).unwrap())]),
        )
        .rule(&["A"], "B", 1.0)
        .type_reduction(TypeReduction::CenterOfSets)
        .build()
        .unwrap();
        let mut ws = fls.workspace();
        let out = fls.eval(&[0.3], &mut ws).unwrap();
        let c = fls.consequent_centroids()[0];
        assert_eq!((out.yl, out.yr), (c.lo, c.hi));
        assert!(c.lo < 0.3 && c.hi > 0.3);
    }

    #[test]
    fn all_lower_firing_zero_still_reduces() {
        // Lower MFs of zero height everywhere except a thin core: at x = 0.5 every lower grade is 0.
        let mf = |c: f64| Mf::triangle([c - 1.0, c, c + 1.0], [c - 0.1, c, c + 0.1], 1.0).unwrap();
        let fls = FlsBuilder::new(
            vec![Variable::new("x", [-1.0, 1.0], vec![("N", mf(-0.0)), ("P", mf(1.0))])],
            Variable::new("y", [-1.0, 1.0], vec![("N", tri(-0.5, 0.5)), ("P", tri(0.5, 0.5))]),
        )
        .rule(&["N"], "N", 1.0)
        .rule(&["P"], "P", 1.0)
        .type_reduction(TypeReduction::Height)
        .build()
        .unwrap();
        let mut ws = fls.workspace();
        let out = fls.eval(&[0.5], &mut ws).unwrap();
        assert!(fls.firing(&mut ws).iter().all(|f| f.lo == 0.0 && f.hi > 0.0));
        // With no lower weight anywhere the ends are the extreme consequents that fire.
        assert_eq!((out.yl, out.yr), (-0.5, 0.5));
    }

    #[test]
    fn non_finite_and_wrong_arity_inputs_are_errors() {
        let fls = gapped(TypeReduction::Height);
        let mut ws = fls.workspace();
        assert_eq!(fls.eval(&[f64::NAN], &mut ws).unwrap_err().to_string(), "input 0 is NaN; expected a finite number");
        assert!(fls.eval(&[f64::INFINITY], &mut ws).is_err());
        assert_eq!(fls.eval(&[0.1, 0.2], &mut ws).unwrap_err(), EvalError::Arity { got: 2, expected: 1 });
    }

    #[test]
    fn build_errors_name_the_problem() {
        let b = FlsBuilder::new(
            vec![Variable::new("x", [-1.0, 1.0], vec![("N", tri(-0.7, 0.3))])],
            Variable::new("y", [-1.0, 1.0], vec![("N", tri(-0.5, 0.5))]),
        );
        let e = b.clone().rule(&["Q"], "N", 1.0).build().unwrap_err();
        assert_eq!(e.to_string(), "rule 0: variable `x` has no term `Q` (terms: N)");
        assert!(b.clone().rule(&["N"], "N", 1.5).build().is_err());
        assert!(b.clone().build().is_err());
        assert!(b.rule(&["N", "N"], "N", 1.0).build().is_err());
    }

    /// The AVX2 fuzzification and the portable one give the same grades, bit for bit, so a
    /// trace does not depend on the CPU it was computed on.
    #[test]
    fn vector_fuzzification_is_bit_identical_to_the_portable_one() {
        let g = |m: f64| Mf::gaussian([m - 0.05, m + 0.05], [0.12, 0.15], 0.8).unwrap();
        let terms = |k: usize| (0..k).map(|t| (format!("T{t}"), g(-1.0 + 2.0 * t as f64 / (k - 1) as f64))).collect();
        let fls = FlsBuilder::new(
            vec![Variable::new("e", [-1.0, 1.0], terms(7)), Variable::new("de", [-1.0, 1.0], terms(5))],
            Variable::new("u", [-1.0, 1.0], vec![("N", g(-0.5)), ("P", g(0.5))]),
        )
        .rule(&["T0", "T0"], "N", 1.0)
        .rule(&["T6", "T4"], "P", 1.0)
        .build()
        .unwrap();
        let mut portable = fls.clone();
        portable.gaussians.as_mut().unwrap().avx2 = false;
        let (mut a, mut b) = (fls.workspace(), portable.workspace());
        for k in 0..=400 {
            let x = [-1.3 + 0.0065 * k as f64, (0.37 * k as f64).sin()];
            let (ya, yb) = (fls.eval(&x, &mut a).unwrap(), portable.eval(&x, &mut b).unwrap());
            assert_eq!(
                a.mu.iter().map(|g| g.to_bits()).collect::<Vec<_>>(),
                b.mu.iter().map(|g| g.to_bits()).collect::<Vec<_>>()
            );
            assert_eq!((ya.yl.to_bits(), ya.yr.to_bits()), (yb.yl.to_bits(), yb.yr.to_bits()));
        }
    }
}
