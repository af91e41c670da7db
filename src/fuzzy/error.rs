//! Errors of building and evaluating a fuzzy system.

use thiserror::Error;

/// Why a membership function, rule base or fuzzy system could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum BuildError {
    /// A membership-function parameter is out of range or the shape is not valid.
    #[error("invalid membership function: {what}")]
    InvalidMf {
        /// What was wrong and what was expected.
        what: String,
    },
    /// A rule names a term that its variable does not have.
    #[error("rule {rule}: variable `{variable}` has no term `{term}` (terms: {known})")]
    UnknownTerm {
        /// Rule index (0-based).
        rule: usize,
        /// Variable name.
        variable: String,
        /// The unknown term.
        term: String,
        /// The terms the variable has, comma separated.
        known: String,
    },
    /// A rule has the wrong number of antecedents.
    #[error("rule {rule}: {got} antecedents, expected one per input ({expected})")]
    Arity {
        /// Rule index (0-based).
        rule: usize,
        /// Antecedents given.
        got: usize,
        /// Number of inputs.
        expected: usize,
    },
    /// A rule weight outside `[0, 1]`.
    #[error("rule {rule}: weight {weight} is outside [0, 1]")]
    Weight {
        /// Rule index (0-based).
        rule: usize,
        /// The weight given.
        weight: f64,
    },
    /// The system has no inputs, no rules, or a variable without terms.
    #[error("{0}")]
    Empty(String),
    /// A universe (range) or domain grid that is not a finite increasing interval.
    #[error("variable `{variable}`: range [{min}, {max}] is not a finite increasing interval")]
    Range {
        /// Variable name.
        variable: String,
        /// Lower end given.
        min: f64,
        /// Upper end given.
        max: f64,
    },
    /// Centroid type reduction needs at least two domain points.
    #[error("centroid type reduction needs at least 2 domain points, got {0}")]
    Grid(usize),
}

/// Why one evaluation of a fuzzy system failed.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum EvalError {
    /// An input is NaN or infinite.
    #[error("input {index} is {value}; expected a finite number")]
    NonFinite {
        /// Input index (0-based).
        index: usize,
        /// The value given.
        value: f64,
    },
    /// The number of inputs differs from the system's.
    #[error("{got} inputs given, the system has {expected}")]
    Arity {
        /// Inputs given.
        got: usize,
        /// Inputs of the system.
        expected: usize,
    },
}
