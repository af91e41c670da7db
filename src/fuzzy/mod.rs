//! Interval type-2 (and type-1) fuzzy logic: membership functions, rule bases, inference and
//! type reduction. No I/O, no DDS: this module depends on nothing else in t2grid.
//!
//! Stages of one evaluation of a [`Fls`] (all allocation-free after [`FlsBuilder::build`]):
//! 1. fuzzify every crisp input into membership intervals `[lower, upper]` ([`Mf::eval`]);
//! 2. fire every rule: the t-norm of its antecedent intervals, times its weight ([`RuleBase`]);
//! 3. type-reduce the fired consequents to `[yl, yr]` ([`TypeReduction`], [`Algorithm`]);
//! 4. defuzzify: `y = (yl + yr) / 2`.
//!
//! A type-1 set is the zero-FOU case of the same types (lower = upper), so type-1 and type-2
//! systems share one code path. The maths is in `docs/models/it2_fls.md`.
//!
//! ```
//! use t2grid::fuzzy::{Algorithm, FlsBuilder, Mf, TNorm, TypeReduction, Variable};
//! let term = |c: f64| Mf::gaussian([c - 0.05, c + 0.05], [0.4, 0.4], 1.0).unwrap();
//! let fls = FlsBuilder::new(
//!     vec![Variable::new("e", [-1.0, 1.0], vec![("N", term(-1.0)), ("Z", term(0.0)), ("P", term(1.0))])],
//!     Variable::new("u", [-1.0, 1.0], vec![("N", term(-1.0)), ("Z", term(0.0)), ("P", term(1.0))]),
//! )
//! .rule(&["N"], "N", 1.0)
//! .rule(&["Z"], "Z", 1.0)
//! .rule(&["P"], "P", 1.0)
//! .t_norm(TNorm::Min)
//! .type_reduction(TypeReduction::CenterOfSets)
//! .algorithm(Algorithm::Ekm)
//! .build()
//! .unwrap();
//! let mut ws = fls.workspace();
//! let out = fls.eval(&[0.3], &mut ws).unwrap();
//! assert!(out.yl <= out.y && out.y <= out.yr && out.y > 0.0);
//! ```

mod error;
mod exp;
mod interval;
mod membership;
pub mod reduction;
mod system;

pub use error::{BuildError, EvalError};
pub use interval::Interval;
pub use membership::Mf;
pub use reduction::Algorithm;
pub use system::{centroid, Fls, FlsBuilder, Output, Rule, TNorm, TypeReduction, Variable, Workspace};
